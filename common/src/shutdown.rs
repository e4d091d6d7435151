//! One shutdown signal for everything a process runs (its role loops, their threads, a
//! supervisor): a `tokio::sync::watch` channel holding whether shutdown was requested. Any
//! clone may request it; every clone sees it. The synchronous role loops poll
//! [`Shutdown::requested`] once per turn; async code can await [`Shutdown::wait`]. Signals
//! (SIGTERM, SIGINT) are bridged to it by the process that owns them (`geonav_system::signals`).

use std::sync::Arc;

use tokio::sync::watch;

/// A shared shutdown request.
#[derive(Clone, Debug)]
pub struct Shutdown {
    sender: Arc<watch::Sender<bool>>,
    receiver: watch::Receiver<bool>,
}

impl Default for Shutdown {
    fn default() -> Self {
        Self::new()
    }
}

impl Shutdown {
    /// A signal nobody has requested yet.
    pub fn new() -> Self {
        let (sender, receiver) = watch::channel(false);
        Self { sender: Arc::new(sender), receiver }
    }

    /// Asks everything that shares this signal to stop (idempotent).
    pub fn request(&self) {
        self.sender.send_replace(true);
    }

    /// Whether shutdown was requested.
    pub fn requested(&self) -> bool {
        *self.receiver.borrow()
    }

    /// Waits until shutdown is requested.
    pub async fn wait(&mut self) {
        // The sender lives as long as any clone of this signal, so the channel never closes
        // under a waiter; an error could only mean it did, and then there is nothing to wait for.
        let _ = self.receiver.wait_for(|requested| *requested).await;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_clone_sees_a_request_made_through_any_other() {
        let a = Shutdown::new();
        let b = a.clone();
        let c = b.clone();
        assert!(!a.requested() && !c.requested());
        c.request();
        assert!(a.requested() && b.requested() && c.requested());
        c.request();
        assert!(a.requested());
    }

    #[test]
    fn a_thread_sees_a_request_made_on_another() {
        let s = Shutdown::new();
        let seen = std::thread::scope(|scope| {
            let watcher = s.clone();
            let handle = scope.spawn(move || {
                while !watcher.requested() {
                    std::thread::yield_now();
                }
                true
            });
            s.request();
            handle.join().unwrap()
        });
        assert!(seen);
    }
}
