//! The FIFO queue of runs waiting for a worker ([`crate::worker`]): at most `capacity` runs
//! are active (queued or running) at once; further ones are refused, and so is every run once
//! the queue is closed (the server shuts down).

use crate::run::Run;
use crate::sync::lock;
use std::collections::VecDeque;
use std::sync::{Arc, Condvar, Mutex};

/// Why a run was not queued.
#[derive(Debug, PartialEq, Eq)]
pub enum Refused {
    Full,
    Closed,
}

pub struct Queue {
    /// Active runs at most: `max_concurrent + queue_len`.
    capacity: usize,
    lines: Mutex<Lines>,
    /// Signalled when a run is queued or the queue closes.
    ready: Condvar,
}

#[derive(Default)]
struct Lines {
    waiting: VecDeque<Arc<Run>>,
    /// Queued + running runs.
    active: usize,
    running: usize,
    closed: bool,
}

impl Lines {
    fn refusal(&self, capacity: usize) -> Option<Refused> {
        if self.closed {
            Some(Refused::Closed)
        } else if self.active >= capacity {
            Some(Refused::Full)
        } else {
            None
        }
    }
}

impl Queue {
    pub fn new(capacity: usize) -> Queue {
        Queue {
            capacity,
            lines: Mutex::new(Lines::default()),
            ready: Condvar::new(),
        }
    }

    /// Why a run would be refused now (checked before its files are written).
    pub fn refusal(&self) -> Option<Refused> {
        lock(&self.lines).refusal(self.capacity)
    }

    /// Queues `run` at the end, unless the queue is full or closed.
    pub fn push(&self, run: Arc<Run>) -> Result<(), Refused> {
        let mut q = lock(&self.lines);
        if let Some(refused) = q.refusal(self.capacity) {
            return Err(refused);
        }
        q.active += 1;
        q.waiting.push_back(run);
        drop(q);
        self.ready.notify_one();
        Ok(())
    }

    /// Takes the run `id` out of the queue if it is still waiting (no worker took it).
    pub fn remove(&self, id: &str) -> bool {
        let mut q = lock(&self.lines);
        let Some(pos) = q.waiting.iter().position(|r| r.id == id) else {
            return false;
        };
        q.waiting.remove(pos);
        q.active -= 1;
        true
    }

    /// Position in the queue (0 = next), if the run is waiting.
    pub fn position(&self, id: &str) -> Option<usize> {
        lock(&self.lines).waiting.iter().position(|r| r.id == id)
    }

    /// (running, queued).
    pub fn load(&self) -> (usize, usize) {
        let q = lock(&self.lines);
        (q.running, q.waiting.len())
    }

    /// The next queued run, counted as running; waits for one, `None` once the queue is
    /// closed and empty.
    pub fn next(&self) -> Option<Arc<Run>> {
        let mut q = lock(&self.lines);
        loop {
            if let Some(r) = q.waiting.pop_front() {
                q.running += 1;
                return Some(r);
            }
            if q.closed {
                return None;
            }
            q = self.ready.wait(q).unwrap_or_else(|e| e.into_inner());
        }
    }

    /// A run taken by [`Queue::next`] has ended.
    pub fn done(&self) {
        let mut q = lock(&self.lines);
        q.running -= 1;
        q.active -= 1;
    }

    /// Refuses new runs from now on and wakes the waiting workers.
    pub fn close(&self) {
        lock(&self.lines).closed = true;
        self.ready.notify_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim_core::RunConfig;

    fn run(id: &str) -> Arc<Run> {
        let dir = std::env::temp_dir().join(id);
        Arc::new(Run::queued(id.into(), dir, RunConfig::default()).unwrap())
    }

    #[test]
    fn runs_leave_in_order_and_the_capacity_counts_queued_and_running() {
        let q = Queue::new(2);
        q.push(run("a")).unwrap();
        q.push(run("b")).unwrap();
        assert_eq!(q.push(run("c")), Err(Refused::Full));
        assert_eq!(q.position("b"), Some(1));
        assert_eq!(q.next().unwrap().id, "a");
        assert_eq!(q.load(), (1, 1));
        assert_eq!(
            q.refusal(),
            Some(Refused::Full),
            "a running run still counts"
        );
        assert!(q.remove("b") && !q.remove("b"));
        q.done();
        assert_eq!((q.load(), q.refusal()), ((0, 0), None));
    }

    #[test]
    fn a_closed_queue_refuses_runs_and_lets_the_workers_go() {
        let q = Arc::new(Queue::new(4));
        let worker = std::thread::spawn({
            let q = q.clone();
            move || q.next().map(|r| r.id.clone())
        });
        std::thread::sleep(std::time::Duration::from_millis(50));
        q.close();
        assert_eq!(worker.join().unwrap(), None);
        assert_eq!(q.push(run("late")), Err(Refused::Closed));
    }
}
