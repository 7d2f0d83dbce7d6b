//! Telling sessions the server is stopping: the listener holds the sending
//! side of a broadcast channel, each session a [`Shutdown`] that it selects
//! on where it waits for a client (as mini-redis's handlers do).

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
