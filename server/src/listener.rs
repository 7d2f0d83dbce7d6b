//! Accepting connections: a semaphore caps the sessions at once (a
//! connection beyond the cap is told the server is full, not queued), each
//! session runs on its own task, and shutdown stops the accepting, tells
//! every session, and gives them a grace period to finish.

use crate::catalog::Catalog;
use crate::config::Config;
use crate::results::ResultsLog;
use crate::session;
use crate::shutdown::Shutdown;
use relplan_protocol::ServerMessage;
use std::net::SocketAddr;
use std::sync::atomic::AtomicU64;
use std::sync::Arc;
use std::time::Duration;
use tokio::io::AsyncWriteExt;
use tokio::net::TcpListener;
use tokio::sync::{broadcast, Semaphore};
use tokio::task::JoinSet;

/// What every session reads.
pub(crate) struct Shared {
    pub(crate) cfg: Config,
    /// Read-only while serving.
    pub(crate) catalog: Catalog,
    pub(crate) log: ResultsLog,
    /// Sessions started so far: session `k` (0-based) gets id `k + 1` and
    /// seed `seed + k`.
    pub(crate) sessions: AtomicU64,
}

/// A server that is listening.
pub struct Running {
    pub addr: SocketAddr,
    stop: broadcast::Sender<()>,
    handle: tokio::task::JoinHandle<()>,
}

impl Running {
    /// Stops accepting and tells every session (dropping the `Running`
    /// does the same, without waiting): a session between rounds
    /// ends at once (with session-end), one in a round plays it out. After
    /// `grace`, sessions still running are dropped (an unfinished round is
    /// not logged). Returns when all is done.
    pub async fn shutdown(self, grace: Duration) {
        let _ = self.stop.send(());
        let mut handle = self.handle;
        if tokio::time::timeout(grace + Duration::from_secs(1), &mut handle)
            .await
            .is_err()
        {
            handle.abort();
        }
    }

    /// Waits until the server stops (it stops only when shut down).
    pub async fn wait(self) {
        let _ = self.handle.await;
    }
}

/// Binds and starts serving; returns at once with the address bound.
pub async fn start(cfg: Config, catalog: Catalog) -> std::io::Result<Running> {
    start_with_grace(cfg, catalog, Duration::from_secs(5)).await
}

/// [`start`], with the grace period sessions get at shutdown.
pub async fn start_with_grace(
    cfg: Config,
    catalog: Catalog,
    grace: Duration,
) -> std::io::Result<Running> {
    let log = ResultsLog::open(cfg.log.as_deref())?;
    let listener = TcpListener::bind((cfg.bind, cfg.port)).await?;
    let addr = listener.local_addr()?;
    let slots = Arc::new(Semaphore::new(cfg.max_connections));
    let shared = Arc::new(Shared {
        cfg,
        catalog,
        log,
        sessions: AtomicU64::new(0),
    });
    let (stop, _) = broadcast::channel(1);
    let mut stopping = Shutdown::new(stop.subscribe());
    let handle = tokio::spawn(async move {
        let mut tasks = JoinSet::new();
        loop {
            tokio::select! {
                _ = stopping.recv() => break,
                acc = listener.accept() => {
                    let Ok((stream, peer)) = acc else { continue };
                    let _ = stream.set_nodelay(true);
                    match slots.clone().try_acquire_owned() {
                        Ok(permit) => {
                            let shared = shared.clone();
                            let shutdown = stopping.subscribe();
                            tasks.spawn(async move {
                                let _permit = permit;
                                if let Err(e) = session::run(stream, &shared, shutdown).await {
                                    tracing::info!(%peer, "session ended: {e}");
                                }
                            });
                        }
                        Err(_) => {
                            tracing::warn!(%peer, "connection refused: the server is full");
                            tasks.spawn(async move {
                                let mut s = stream;
                                let msg = ServerMessage::Error {
                                    message: "the server is full; try again later".into(),
                                };
                                let _ = tokio::time::timeout(Duration::from_secs(1), s.write_all(&msg.encode())).await;
                            });
                        }
                    }
                }
                Some(_) = tasks.join_next(), if !tasks.is_empty() => {}
            }
        }
        drop(listener);
        // Sessions were told; they get the grace period, then are dropped.
        let finished =
            tokio::time::timeout(grace, async { while tasks.join_next().await.is_some() {} }).await;
        if finished.is_err() {
            tracing::warn!(
                "{} session(s) still running after the grace period: dropped",
                tasks.len()
            );
        }
        tasks.abort_all();
    });
    Ok(Running { addr, stop, handle })
}
