//! Parallel passes that keep each thread on the same part of the particles.
//!
//! The memory-bound passes of a step (the cell list's passes, the gather into cell order, the
//! RK4 stage updates) each touch every particle once, with little arithmetic. On the
//! development machine a cache line that the other core wrote last costs about four times as
//! much to read as one this core wrote (docs/performance.md), and with rayon's work stealing a
//! chunk lands on either thread. [`for_each_balanced`] cuts a pass's items (chunks, blocks of rows) into one
//! contiguous run per thread by their work, the caller on run 0, a thread done with its run
//! taking the far ends of the others' (a late or slowed thread's share is taken over; the caller
//! never waits for a sleeping thread to wake): with the particles numbered row by row, close to
//! the cell order, the same runs of the particle order and of the cell order hold mostly the
//! same particles, so a core mostly reads what it wrote itself in the pass before. No pass is a
//! `rayon::broadcast` (which needs every thread to take part: a thread waiting in
//! `rayon::yield_now` does not run it).
//!
//! [`keep_awake`] keeps the pool's other threads waiting for work (not asleep) through a step,
//! so that each pass finds them ready.
//!
//! [`part_ranges`] and [`split_mut`] cut a range into parts aligned to [`ALIGN`] elements.

use std::ops::Range;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

/// The parts' boundaries are multiples of this many elements (the rates' chunk).
pub const ALIGN: usize = 512;

/// The `parts` contiguous parts of `0..n`, in order: boundaries at multiples of [`ALIGN`], as
/// even as that allows (the last part ends at `n`; parts may be empty when `n` is small).
pub fn part_ranges(n: usize, parts: usize) -> impl Iterator<Item = Range<usize>> + Clone {
    cuts(n.div_ceil(ALIGN), parts, ALIGN, n)
}

/// Part t of `chunks` chunks of `unit` elements (`n` in all) starts at chunk ⌊t·chunks/parts⌋.
fn cuts(
    chunks: usize,
    parts: usize,
    unit: usize,
    n: usize,
) -> impl Iterator<Item = Range<usize>> + Clone {
    let parts = parts.max(1);
    let at = move |t: usize| ((t * chunks / parts) * unit).min(n);
    (0..parts).map(move |t| at(t)..at(t + 1))
}

fn split_at_cuts<T>(
    v: &mut [T],
    cuts: impl Iterator<Item = Range<usize>>,
) -> impl Iterator<Item = &mut [T]> {
    let mut rest = v;
    let mut at = 0;
    cuts.map(move |r| {
        let (head, tail) = std::mem::take(&mut rest).split_at_mut(r.end - at);
        rest = tail;
        at = r.end;
        head
    })
}

/// `v` cut at the boundaries of [`part_ranges`]`(v.len(), parts)`.
pub fn split_mut<T>(v: &mut [T], parts: usize) -> impl Iterator<Item = &mut [T]> {
    let n = v.len();
    split_at_cuts(v, part_ranges(n, parts))
}

/// Number of parts a pass is cut into: the threads of the current pool.
pub fn threads() -> usize {
    rayon::current_num_threads()
}

/// Elements per chunk of a [`for_each_balanced`] pass over `n` elements of equal work: about
/// eight chunks per thread, a multiple of [`ALIGN`].
pub fn chunk_len(n: usize) -> usize {
    n.div_ceil(8 * threads()).div_ceil(ALIGN).max(1) * ALIGN
}

/// Where each of `t` runs starts (and, last, where the items end): run k starts at the first
/// item before which the running weight reaches k/t of the total.
fn balanced_starts(w: &[usize], t: usize) -> Vec<usize> {
    let total: usize = w.iter().sum();
    let mut starts = vec![w.len(); t + 1];
    starts[0] = 0;
    let (mut run, mut k) = (0usize, 1usize);
    for (i, wi) in w.iter().enumerate() {
        while k < t && run * t >= k * total {
            starts[k] = i;
            k += 1;
        }
        run += wi;
    }
    starts
}

/// Run `f` once on every item, in parallel: the items are cut into one contiguous run per pool
/// thread, of about equal total `weight`; the calling thread starts on run 0 and the others on
/// the rest (with two threads, each pass's runs then land on the same threads, so a thread mostly
/// reads what it wrote in the pass before); a thread that has finished its own run takes the not
/// yet started items from the far end of the other runs, one at a time.
/// With one thread, or a single item, the items run in order on the caller. The order in which
/// items run is not fixed: `f` must write disjoint data. (Each call allocates four vectors of
/// one entry per item or per thread, and rayon one job per thread beyond the caller's.)
pub fn for_each_balanced<I: Send>(
    items: Vec<I>,
    weight: impl Fn(&I) -> usize,
    f: impl Fn(I) + Sync,
) {
    // no more runs than items: a pool larger than the work (or than the machine) would spawn,
    // and wake, a job per thread for nothing
    let t = threads().min(items.len());
    if t <= 1 {
        items.into_iter().for_each(f);
        return;
    }
    let w: Vec<usize> = items.iter().map(&weight).collect();
    let starts = balanced_starts(&w, t);
    let slots: Vec<Mutex<Option<I>>> = items.into_iter().map(|i| Mutex::new(Some(i))).collect();
    // the items of run r not yet started
    let left: Vec<Mutex<Range<usize>>> = (0..t)
        .map(|r| Mutex::new(starts[r]..starts[r + 1]))
        .collect();
    let take = |i: usize| {
        slots[i]
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
            .expect("each item is taken once")
    };
    let lock = |r: usize| left[r].lock().unwrap_or_else(|e| e.into_inner());
    // Run r's worker does run r from its front, then the others' from their ends. The caller
    // does run 0 at once and the other runs are spawned for the pool's threads to take: a worker
    // the caller pops back unstarted finds its items taken and returns, so the caller never
    // waits for a sleeping thread to wake (`broadcast` would wait for each thread's turn: the
    // passes of a 10⁴-point step are shorter than the ≈ 40 µs a sleeping thread takes to wake).
    let worker = |me: usize| {
        loop {
            let next = lock(me).next();
            match next {
                Some(i) => f(take(i)),
                None => break,
            }
        }
        for r in (1..t).map(|d| (me + d) % t) {
            loop {
                let next = lock(r).next_back();
                match next {
                    Some(i) => f(take(i)),
                    None => break,
                }
            }
        }
    };
    rayon::scope(|s| {
        for r in 1..t {
            let worker = &worker;
            s.spawn(move |_| worker(r));
        }
        worker(0);
    });
}

/// Sets the flag when dropped (however the scope ends: a panic included).
pub(crate) struct SetOnDrop<'a>(pub(crate) &'a AtomicBool);

impl Drop for SetOnDrop<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Release);
    }
}

/// Run `f` on the calling thread while the pool's other threads stay awake: each waits in
/// `rayon::yield_now` (running whatever the passes of `f` spawn) until `f` returns, instead of
/// falling asleep between passes and taking ≈ 40 µs to wake for the next one
/// (docs/performance.md). A helper that lands on the calling thread itself (popped back by it,
/// unstarted or while it waits inside `f`) returns at once, so no thread ever waits on itself.
pub fn keep_awake<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    let t = threads();
    if t == 1 {
        return f();
    }
    let done = AtomicBool::new(false);
    let done = &done;
    rayon::scope(move |s| {
        // (the scope's body runs on a pool thread even when called from outside the pool)
        let caller = rayon::current_thread_index();
        for _ in 1..t {
            s.spawn(move |_| {
                if rayon::current_thread_index() == caller {
                    return;
                }
                while !done.load(Ordering::Acquire) {
                    if rayon::yield_now() != Some(rayon::Yield::Executed) {
                        std::hint::spin_loop();
                    }
                }
            });
        }
        let _done = SetOnDrop(done);
        f()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_cover_the_range_in_order_at_aligned_boundaries() {
        for n in [0, 1, 511, 512, 513, 10_000, 40_000, 1_000_003] {
            for parts in 1..=7 {
                let r: Vec<_> = part_ranges(n, parts).collect();
                assert_eq!(r.len(), parts);
                assert_eq!(r[0].start, 0);
                assert_eq!(r[parts - 1].end, n);
                for w in r.windows(2) {
                    assert_eq!(w[0].end, w[1].start);
                    assert!(w[0].end % ALIGN == 0 || w[0].end == n);
                }
                // as even as the alignment allows
                let chunks = n.div_ceil(ALIGN);
                for p in &r {
                    assert!(p.len() <= (chunks.div_ceil(parts)) * ALIGN);
                }
                let mut v: Vec<usize> = (0..n).collect();
                let lens: Vec<usize> = split_mut(&mut v, parts).map(|s| s.len()).collect();
                assert_eq!(lens, r.iter().map(|p| p.len()).collect::<Vec<_>>());
            }
        }
    }

    #[test]
    fn runs_are_cut_by_weight() {
        // weights 1..=40, total 820: the weight before item 28 is Σ_{i<28} (i+1) = 406 < 410,
        // before item 29 it is 435: the second run starts at 29
        let w: Vec<usize> = (1..=40).collect();
        assert_eq!(balanced_starts(&w, 2), vec![0, 29, 40]);
        assert_eq!(balanced_starts(&w, 1), vec![0, 40]);
        // equal weights: even runs; more runs than items: empty runs at the end
        assert_eq!(balanced_starts(&[1; 9], 3), vec![0, 3, 6, 9]);
        assert_eq!(balanced_starts(&[5, 5], 4), vec![0, 1, 1, 2, 2]);
        assert_eq!(balanced_starts(&[], 2), vec![0, 0, 0]);
    }

    #[test]
    fn balanced_items_run_once_each() {
        for t in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .unwrap();
            pool.install(|| {
                // weights 1..=40: run t of 2 threads starts where the running sum reaches half
                let n = 40;
                let ran: Vec<Mutex<Vec<usize>>> = (0..n).map(|_| Mutex::new(Vec::new())).collect();
                let items: Vec<usize> = (0..n).collect();
                for_each_balanced(
                    items,
                    |&i| i + 1,
                    |i| {
                        let who = rayon::current_thread_index().unwrap_or(0);
                        ran[i].lock().unwrap().push(who);
                    },
                );
                for r in &ran {
                    assert_eq!(r.lock().unwrap().len(), 1, "every item exactly once");
                }
            });
        }
    }

    #[test]
    fn a_stalled_thread_s_items_are_taken_by_the_other() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        pool.install(|| {
            // the other thread stalls on the first item it takes (until the caller has done 15
            // items): the caller does its run 0 (items 0..10), then must take the rest of run 1
            // (items 10..20) from its far end
            let caller = rayon::current_thread_index().unwrap();
            let done = std::sync::atomic::AtomicUsize::new(0);
            let who: Vec<Mutex<Option<usize>>> = (0..20).map(|_| Mutex::new(None)).collect();
            for_each_balanced(
                (0..20).collect(),
                |_| 1,
                |i: usize| {
                    let me = rayon::current_thread_index().unwrap();
                    if me != caller {
                        while done.load(std::sync::atomic::Ordering::Acquire) < 15 {
                            std::hint::spin_loop();
                        }
                    } else {
                        done.fetch_add(1, std::sync::atomic::Ordering::Release);
                    }
                    *who[i].lock().unwrap() = Some(me);
                },
            );
            // (the other thread may have woken too late to take any item: then the caller ran
            // them all)
            let who: Vec<usize> = who.iter().map(|w| w.lock().unwrap().unwrap()).collect();
            assert!(who[..10].iter().all(|&w| w == caller), "{who:?}");
            assert!(who[15..].iter().all(|&w| w == caller), "{who:?}");
        });
    }

    #[test]
    fn keep_awake_runs_nested_passes_and_ends_on_a_panic() {
        let pass = || {
            // passes separated by serial gaps, one with a nested join, as in a step
            let mut total = 0;
            for p in 0..20 {
                let ran: Vec<Mutex<usize>> = (0..64).map(|_| Mutex::new(0)).collect();
                for_each_balanced(
                    (0..64).collect(),
                    |_| 1,
                    |i: usize| {
                        let (a, b) = rayon::join(|| i, || 1);
                        *ran[i].lock().unwrap() += a + b - i;
                    },
                );
                assert!(ran.iter().all(|r| *r.lock().unwrap() == 1), "pass {p}");
                total += 1;
                std::thread::sleep(std::time::Duration::from_micros(200));
            }
            total
        };
        for t in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .unwrap();
            assert_eq!(pool.install(|| keep_awake(pass)), 20, "{t} threads");
            // a panic inside ends the helpers too (no hang) and reaches the caller
            let r = pool.install(|| {
                std::panic::catch_unwind(|| keep_awake(|| -> usize { panic!("inside") }))
            });
            assert!(r.is_err(), "{t} threads");
        }
        // called from outside any pool: the body then runs on a thread of the global pool
        assert_eq!(keep_awake(pass), 20);
    }
}
