//! A vision stage on a thread of its own, as on the robot, where the thresholder and the
//! detector run beside the camera: [`Worker::submit`] hands it a job and returns at once,
//! [`Worker::wait`] collects the oldest result not yet collected. The caller decides, in
//! simulated time, which frames go in and when their results are used, so the results do not
//! depend on wall-clock timing; the thread only lets the work overlap the rendering of the
//! next frames.

use std::collections::VecDeque;
use std::sync::mpsc::{self, Receiver, Sender};
use std::thread::JoinHandle;

use crate::vision::error::VisionError;

/// A stage's result.
type Outcome<R> = Result<R, VisionError>;

/// A stage that turns jobs `J` into results `R` on its own thread, in order.
pub struct Worker<J, R> {
    jobs: Option<Sender<J>>,
    results: Receiver<Outcome<R>>,
    thread: Option<JoinHandle<()>>,
    in_flight: usize,
    name: &'static str,
}

impl<J: Send + 'static, R: Send + 'static> Worker<J, R> {
    /// Starts thread `name`, which builds its state with `init` and then runs `work` on each
    /// job in the order submitted. An `init` error (its message) is the result of every job.
    pub fn spawn<S, I, F>(name: &'static str, init: I, mut work: F) -> Result<Self, VisionError>
    where
        I: FnOnce() -> Outcome<S> + Send + 'static,
        F: FnMut(&mut S, J) -> Outcome<R> + Send + 'static,
    {
        let (jobs, inbox) = mpsc::channel::<J>();
        let (outbox, results) = mpsc::channel();
        let thread = std::thread::Builder::new()
            .name(name.into())
            .spawn(move || {
                let mut state = init().map_err(|e| e.to_string());
                for job in inbox {
                    let result = match &mut state {
                        Ok(state) => work(state, job),
                        Err(e) => Err(VisionError::Inference(format!("starting the {name}: {e}"))),
                    };
                    if outbox.send(result).is_err() {
                        break;
                    }
                }
            })
            .map_err(|e| VisionError::Inference(format!("starting the {name} thread: {e}")))?;
        Ok(Self {
            jobs: Some(jobs),
            results,
            thread: Some(thread),
            in_flight: 0,
            name,
        })
    }

    /// Jobs submitted whose results are not yet collected.
    pub fn in_flight(&self) -> usize {
        self.in_flight
    }

    /// Queues a job; returns at once.
    pub fn submit(&mut self, job: J) -> Result<(), VisionError> {
        self.jobs
            .as_ref()
            .and_then(|jobs| jobs.send(job).ok())
            .ok_or_else(|| self.stopped())?;
        self.in_flight += 1;
        Ok(())
    }

    /// Waits for the result of the oldest job in flight.
    pub fn wait(&mut self) -> Result<R, VisionError> {
        if self.in_flight == 0 {
            return Err(VisionError::Inference(format!(
                "no frame was submitted to the {}",
                self.name
            )));
        }
        self.in_flight -= 1;
        self.results.recv().map_err(|_| self.stopped())?
    }

    /// Drops every result still in flight (e.g. when an attempt ends while the stage
    /// works), so the next attempt starts with the worker idle.
    pub fn discard(&mut self) -> Result<(), VisionError> {
        while self.in_flight > 0 {
            self.wait()?;
        }
        Ok(())
    }

    fn stopped(&self) -> VisionError {
        VisionError::Inference(format!("the {} thread has stopped", self.name))
    }
}

impl<J, R> Drop for Worker<J, R> {
    fn drop(&mut self) {
        self.jobs = None;
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

/// Values that come due a fixed simulated latency after they are put in, in order: a
/// pipelined stage's results (each frame's find is handed on at the first camera tick at or
/// after its capture time plus the latency).
#[derive(Clone, Debug, PartialEq)]
pub struct DelayLine<T> {
    /// Simulated time from putting a value in to its use (s).
    latency_s: f64,
    pending: VecDeque<(f64, T)>,
}

/// Slack on simulated times compared tick against tick (s).
pub const TIME_EPS_S: f64 = 1e-9;

impl<T> DelayLine<T> {
    /// An empty line of `latency_s` (s, ≥ 0).
    pub fn new(latency_s: f64) -> Self {
        Self {
            latency_s,
            pending: VecDeque::new(),
        }
    }

    /// Its latency (s).
    pub fn latency_s(&self) -> f64 {
        self.latency_s
    }

    /// Puts in `value`, taken at `time_s` (s).
    pub fn push(&mut self, time_s: f64, value: T) {
        self.pending.push_back((time_s + self.latency_s, value));
    }

    /// Takes out every value due by `time_s`, oldest first.
    pub fn due(&mut self, time_s: f64) -> impl Iterator<Item = T> + '_ {
        let n = self
            .pending
            .iter()
            .take_while(|(ready_s, _)| *ready_s <= time_s + TIME_EPS_S)
            .count();
        self.pending.drain(..n).map(|(_, v)| v)
    }

    /// Values put in and not yet due.
    pub fn len(&self) -> usize {
        self.pending.len()
    }

    /// Whether nothing is pending.
    pub fn is_empty(&self) -> bool {
        self.pending.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_value_comes_due_after_its_latency_and_in_order() {
        let mut line = DelayLine::new(0.1);
        line.push(0.0, 'a');
        assert_eq!(line.due(0.05).count(), 0);
        line.push(0.1, 'b');
        assert_eq!(line.due(0.1).collect::<Vec<_>>(), ['a']);
        line.push(0.2, 'c');
        assert_eq!(line.due(0.35).collect::<Vec<_>>(), ['b', 'c']);
        assert!(line.is_empty());
    }

    #[test]
    fn no_latency_gives_a_value_back_at_once() {
        let mut line = DelayLine::new(0.0);
        line.push(1.0, 7);
        assert_eq!(line.due(1.0).collect::<Vec<_>>(), [7]);
    }

    #[test]
    fn results_come_back_in_the_order_submitted() {
        let mut w = Worker::spawn("doubler", || Ok(2), |k: &mut i32, j: i32| Ok(j * *k)).unwrap();
        for j in 0..5 {
            w.submit(j).unwrap();
        }
        assert_eq!(w.in_flight(), 5);
        let got: Vec<i32> = (0..5).map(|_| w.wait().unwrap()).collect();
        assert_eq!(got, [0, 2, 4, 6, 8]);
        assert!(w.wait().is_err(), "nothing in flight");
    }

    #[test]
    fn an_init_error_is_every_jobs_result() {
        let mut w: Worker<u8, u8> = Worker::spawn(
            "broken",
            || Err::<(), _>(VisionError::Inference("no model".into())),
            |_, j| Ok(j),
        )
        .unwrap();
        w.submit(1).unwrap();
        assert!(w.wait().unwrap_err().to_string().contains("no model"));
    }
}
