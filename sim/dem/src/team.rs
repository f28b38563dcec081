//! Threads kept at hand for the force passes of a run of steps ([`super::engine::Engine::run`]).
//!
//! A pass is one parallel loop a step. Handed to rayon, each pass waits for a sleeping worker to
//! wake and steal its part, which on a virtual machine can take longer than the pass itself (a
//! 29 184-grain pass is half a millisecond). A team's helpers instead wait for the next pass
//! spinning — running any other rayon work meanwhile (the list rebuilds' loops) — and join it
//! as soon as it is posted. Helpers that join late just find less left to do: the pass hands out
//! its work itself, so who runs what does not change a bit. A helper that sees no pass for
//! [`GIVE_UP`] leaves (the run goes on with fewer threads): a rayon thread that picked up a
//! helper's job while it waited on work of its own must get back to it.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering::SeqCst};
use std::sync::Mutex;

/// How long a helper waits for a pass, with nothing else to run, before it leaves the team: far
/// longer than a step's serial part, a list rebuild's included (10–20 ms for 30 000 grains).
const GIVE_UP: std::time::Duration = std::time::Duration::from_millis(250);

/// The pass being run, as the helpers see it.
type Job = &'static (dyn Fn() + Sync);

pub(super) struct Team {
    /// The helpers and the thread that runs the steps, and that thread's index in the pool.
    threads: usize,
    owner: AtomicUsize,
    /// Counts the passes posted.
    posted: AtomicUsize,
    job: Mutex<Option<Job>>,
    /// Helpers inside a pass (or about to look for one).
    active: AtomicUsize,
    stop: AtomicBool,
}

impl Team {
    /// A team of `helpers` and the thread that runs the steps and posts the passes, which
    /// [`Team::lead`] names.
    pub fn new(helpers: usize) -> Team {
        Team {
            threads: helpers + 1,
            owner: AtomicUsize::new(usize::MAX),
            posted: AtomicUsize::new(0),
            job: Mutex::new(None),
            active: AtomicUsize::new(0),
            stop: AtomicBool::new(false),
        }
    }

    pub fn threads(&self) -> usize {
        self.threads
    }

    /// A helper's life: join each pass posted until told to stop. The thread that runs the steps
    /// returns at once should it pick up a helper's job itself (waiting in a loop of its own, as
    /// rayon's threads run queued jobs while they wait): it would wait for itself.
    pub fn help(&self) {
        if rayon::current_thread_index() == Some(self.owner.load(SeqCst)) {
            return;
        }
        let mut seen = self.posted.load(SeqCst);
        let mut idle_since = std::time::Instant::now();
        while !self.stop.load(SeqCst) {
            let now = self.posted.load(SeqCst);
            if now == seen {
                if rayon::yield_now() == Some(rayon::Yield::Executed) {
                    idle_since = std::time::Instant::now();
                } else if idle_since.elapsed() > GIVE_UP {
                    // No pass for a while: this thread may be needed below on its own stack
                    // (two runs each helping the other's team, each owner inside the other's
                    // loop, would wait for each other for ever). The run goes on without it.
                    return;
                } else {
                    std::hint::spin_loop();
                }
                continue;
            }
            seen = now;
            idle_since = std::time::Instant::now();
            self.active.fetch_add(1, SeqCst);
            let job = *self.job.lock().unwrap();
            if let Some(job) = job {
                job();
            }
            self.active.fetch_sub(1, SeqCst);
        }
    }

    /// Runs `job` on this thread and on every helper that joins before it is done; returns when
    /// no helper runs it any more. `job` must itself share out its work and end, on each thread,
    /// when none is left.
    pub fn run(&self, job: &(dyn Fn() + Sync)) {
        // SAFETY: the reference is withdrawn below before this returns, and no helper still
        // holds it then: a helper counts itself active before it takes the job, and the wait
        // for none to be active comes after the withdrawal.
        let job_static: Job = unsafe { std::mem::transmute::<&(dyn Fn() + Sync), Job>(job) };
        *self.job.lock().unwrap() = Some(job_static);
        self.posted.fetch_add(1, SeqCst);
        job();
        *self.job.lock().unwrap() = None;
        while self.active.load(SeqCst) != 0 {
            std::hint::spin_loop();
        }
    }

    /// Names the calling thread as the one that runs the steps (before the helpers start).
    pub fn lead(&self) {
        self.owner.store(rayon::current_thread_index().unwrap_or(usize::MAX), SeqCst);
    }

    /// Tells the helpers to return.
    pub fn stop(&self) {
        self.stop.store(true, SeqCst);
    }
}
