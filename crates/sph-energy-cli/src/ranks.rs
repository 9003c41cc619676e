//! `mpirun -np N sph-energy …` (the `mpi` feature): rank 0 runs the command over the ranks, the
//! others follow it (`run` of a case file, `resume` of a run directory: a 2D case in the plain
//! form; `bench --mpi` on every rank); any other command is refused on more than one rank,
//! naming what runs there.

use crate::args::{Cli, Command};
use anyhow::{Result, bail};
use sph_energy::comm::Comm;
use sph_energy::run::three_d::{abort_followers, follow};

/// The MPI universe where this process is one of several ranks, with the number of ranks on
/// this node; `None` alone (one rank, or no MPI launcher: the command runs as one process).
pub fn universe() -> Result<Option<(mpi::environment::Universe, usize)>> {
    let Some((u, _)) = mpi::initialize_with_threading(mpi::Threading::Funneled) else {
        bail!("MPI was initialised twice");
    };
    use mpi::traits::Communicator;
    let world = u.world();
    if world.size() == 1 {
        return Ok(None);
    }
    let node = world.split_shared(world.rank()).size() as usize;
    Ok(Some((u, node)))
}

/// The command on this rank of `comm`.
pub fn dispatch(cli: Cli, comm: &dyn Comm) -> Result<()> {
    if let Command::Bench(a) = &cli.command
        && a.mpi
    {
        // every rank takes the bench's steps (no rank 0 driving)
        return crate::bench::bench_ranks(a, comm);
    }
    if comm.rank() != 0 {
        // a signal to the job (mpirun passes SIGINT/SIGTERM to every rank) is rank 0's to act
        // on: it checkpoints with the others' particles, then tells them to stop
        for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            let _ = signal_hook::flag::register(
                sig,
                std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false)),
            );
        }
        // whatever ends the run, rank 0 says it (its error names a rank's failure to set up, or
        // the step that failed on every rank); a follower exiting with a failure first would
        // have mpirun abort rank 0 before it writes its last files and its message
        let _ = follow(comm);
        return Ok(());
    }
    match cli.command {
        Command::Run { case, out }
            if std::fs::read_to_string(&case)
                .is_ok_and(|t| sph_energy::case::three_d::is_3d(&t)) =>
        {
            crate::run_3d_case(&case, &out, Some(comm))
        }
        Command::Resume { dir, ckpt } if crate::is_3d_dir(&dir) => {
            crate::resume_3d(&dir, &ckpt, Some(comm))
        }
        // a 2D case in the plain form (its box's dummy walls and δ-SPH; refused otherwise)
        Command::Run { case, out } => {
            let c = match sph_energy::case::Case::from_file(&case) {
                Ok(c) => c,
                Err(e) => {
                    abort_followers(comm);
                    return Err(e.into());
                }
            };
            crate::runs::execute(&c, &out, Some(comm)).map(|_| ())
        }
        Command::Resume { dir, ckpt } => {
            crate::runs::resume_run(&dir, &ckpt, Some(comm)).map(|_| ())
        }
        _ => {
            abort_followers(comm);
            bail!(
                "on {} MPI ranks only `run` of a case file, `resume` of a run and `bench --mpi` \
                 go over the ranks (the other commands run on one process: without mpirun)",
                comm.size()
            )
        }
    }
}
