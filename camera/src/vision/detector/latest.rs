//! A one-slot mailbox between the camera and a slower detector: a new frame replaces the one
//! still waiting, so the detector always processes the newest frame and never falls behind
//! (thesis §2.5.5).

use std::sync::{Condvar, Mutex, PoisonError};

/// The newest value posted and not yet taken, plus how many were overwritten unseen.
#[derive(Debug)]
pub struct Latest<T> {
    slot: Mutex<Slot<T>>,
    posted: Condvar,
}

#[derive(Debug)]
struct Slot<T> {
    value: Option<T>,
    dropped: u64,
    closed: bool,
}

impl<T> Default for Slot<T> {
    fn default() -> Self {
        Self {
            value: None,
            dropped: 0,
            closed: false,
        }
    }
}

impl<T> Default for Latest<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T> Latest<T> {
    /// An empty mailbox.
    pub fn new() -> Self {
        Self {
            slot: Mutex::new(Slot::default()),
            posted: Condvar::new(),
        }
    }

    /// Posts `value`, replacing (and counting as dropped) one not yet taken.
    pub fn post(&self, value: T) {
        let mut slot = self.slot.lock().unwrap_or_else(PoisonError::into_inner);
        if slot.value.replace(value).is_some() {
            slot.dropped += 1;
        }
        self.posted.notify_one();
    }

    /// Takes the newest value without waiting.
    pub fn try_take(&self) -> Option<T> {
        self.slot
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .value
            .take()
    }

    /// Waits for a value; `None` once [`Self::close`] was called and nothing is left.
    pub fn take(&self) -> Option<T> {
        let mut slot = self.slot.lock().unwrap_or_else(PoisonError::into_inner);
        loop {
            if let Some(v) = slot.value.take() {
                return Some(v);
            }
            if slot.closed {
                return None;
            }
            slot = self
                .posted
                .wait(slot)
                .unwrap_or_else(PoisonError::into_inner);
        }
    }

    /// Wakes the taker for good: [`Self::take`] returns `None` once the slot is empty.
    pub fn close(&self) {
        self.slot
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .closed = true;
        self.posted.notify_all();
    }

    /// Values overwritten before they were taken.
    pub fn dropped(&self) -> u64 {
        self.slot
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .dropped
    }
}
