//! Telling sessions the server is stopping: [`crate::Running`] holds the
//! one sending side of a broadcast channel; the listener and each session
//! hold a [`Shutdown`] that they select on where they wait (as mini-redis's
//! handlers do). Sending, or dropping the `Running`, is the signal.

use tokio::sync::broadcast;

/// A session's view of the server's shutdown.
#[derive(Debug)]
pub(crate) struct Shutdown {
    /// Set once the signal has been received.
    is_shutdown: bool,
    notify: broadcast::Receiver<()>,
}

impl Shutdown {
    pub(crate) fn new(notify: broadcast::Receiver<()>) -> Shutdown {
        Shutdown {
            is_shutdown: false,
            notify,
        }
    }

    /// Another view of the same shutdown, for a new session (a session
    /// that starts after the signal sees it at once).
    pub(crate) fn subscribe(&self) -> Shutdown {
        Shutdown {
            is_shutdown: self.is_shutdown,
            notify: self.notify.resubscribe(),
        }
    }

    /// Waits until the server stops (at once if it already has). A lagged
    /// or closed channel means the same: the sender sent or went away.
    pub(crate) async fn recv(&mut self) {
        if self.is_shutdown {
            return;
        }
        let _ = self.notify.recv().await;
        self.is_shutdown = true;
    }
}
