//! Criterion benchmarks of the three pieces the solver's speed is made of: the kernel, the
//! neighbour build and one right-hand-side evaluation, on the paper's standing wave (Re = 125,
//! ε = 0.1, h/Δx = 2.8). `cargo bench --bench solver`; the whole-step figures come from
//! `sph-energy bench` (docs/performance.md).

use criterion::{BatchSize, Criterion, Throughput, criterion_group};
use sph_energy::bench::Workload;
use sph_energy::kernel::WendlandC2;
use sph_energy::lanes::SimdForm;
use sph_energy::neighbours::CellList;
use sph_energy::scheme::Workspace;
use std::hint::black_box;

fn kernel(c: &mut Criterion) {
    let k = WendlandC2::new(2.8, 2);
    let r: Vec<f64> = (0..1024).map(|i| 5.6 * (i as f64 + 0.5) / 1024.0).collect();
    let mut g = c.benchmark_group("kernel");
    g.throughput(Throughput::Elements(r.len() as u64));
    g.bench_function("grad_factor", |b| {
        b.iter(|| r.iter().map(|&x| k.grad_factor(black_box(x))).sum::<f64>())
    });
    g.bench_function("w", |b| {
        b.iter(|| r.iter().map(|&x| k.w(black_box(x))).sum::<f64>())
    });
    g.finish();
}

fn neighbours_and_rhs(c: &mut Criterion) {
    for resolution in [50usize, 100] {
        // the workload of `sph-energy bench` (the standing wave after its warm-up steps)
        let w = Workload::standing_wave(resolution, SimdForm::Auto, true).unwrap();
        let s = &w.start;
        let scheme = &w.setup.scheme;
        let mut g = c.benchmark_group(format!("H/dx={resolution}"));
        g.sample_size(20);
        g.throughput(Throughput::Elements(s.len() as u64));
        g.bench_function("neighbour build", |b| {
            let mut cells = CellList::default();
            b.iter(|| {
                cells
                    .build(black_box(&s.pos), &scheme.domain, scheme.kernel.support())
                    .unwrap()
            })
        });
        let mut ws = Workspace::default();
        let pairs = scheme
            .rhs(&mut ws, &s.pos, &s.vel, &s.rho, &s.mass)
            .unwrap()
            .pairs;
        // throughput in pair interactions, as `sph-energy bench` reports it
        g.throughput(Throughput::Elements(pairs));
        g.bench_function("rhs (pairs)", |b| {
            b.iter_batched_ref(
                || (),
                |_| {
                    scheme
                        .rhs(&mut ws, &s.pos, &s.vel, &s.rho, &s.mass)
                        .unwrap()
                },
                BatchSize::SmallInput,
            )
        });
        g.finish();
    }
}

criterion_group!(benches, kernel, neighbours_and_rhs);

/// The benchmarks run on a worker of a rayon pool, as the CLI's commands do, so that the parallel
/// loops are forked from inside the pool (from outside, each loop would be injected and waited
/// for).
fn main() {
    let pool = rayon::ThreadPoolBuilder::new()
        .build()
        .expect("thread pool");
    pool.install(|| {
        benches();
        Criterion::default().configure_from_args().final_summary();
    });
}
