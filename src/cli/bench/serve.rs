//! `relplan bench serve`: per-turn latency through our server with a
//! trivial (noop) client over loopback, and the throughput of many
//! concurrent sessions. Planning is not part of it.

use hdrhistogram::Histogram;
use relplan_protocol::connection::Connection;
use relplan_protocol::{ClientMessage, ServerMessage};
use relplan_server::{Catalog, Config};
use std::net::SocketAddr;
use std::time::{Duration, Instant};

/// What the benchmark measured.
#[derive(Clone, Debug, serde::Serialize)]
pub struct LatencyReport {
    pub instance: String,
    pub turns: u64,
    pub p50_us: f64,
    pub p99_us: f64,
    pub max_us: f64,
    pub sessions: usize,
    /// Turns per second over all concurrent sessions.
    pub concurrent_turns_per_second: f64,
    pub concurrent_seconds: f64,
}

/// Why the benchmark could not run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error("{0}")]
    Io(#[from] std::io::Error),
    #[error("{0}")]
    Connection(#[from] relplan_protocol::connection::ConnectionError),
    #[error("the server sent {0} where the benchmark expected another message")]
    Unexpected(String),
    #[error("a client thread panicked")]
    Panicked,
}

/// One noop client: sends a session request and plays every round,
/// recording each actions → next message round trip (nanoseconds) in
/// `timings` when given. Returns the turns played.
fn noop_client(
    addr: SocketAddr,
    instance: &str,
    mut timings: Option<&mut Histogram<u64>>,
) -> Result<u64, BenchError> {
    let mut c = Connection::open(&addr.ip().to_string(), addr.port(), Duration::from_secs(60))?;
    c.send(&ClientMessage::SessionRequest {
        problem: instance.into(),
        client: "bench".into(),
        input_language: None,
        no_header: false,
    })?;
    let noop = ClientMessage::Actions(Vec::new());
    let round_request = ClientMessage::RoundRequest {
        execute_policy: None,
    };
    let unexpected = |m: ServerMessage| BenchError::Unexpected(format!("{m:?}"));
    let mut turns = 0;
    match c.recv()? {
        ServerMessage::SessionInit { .. } => {}
        m => return Err(unexpected(m)),
    }
    loop {
        c.send(&round_request)?;
        match c.recv()? {
            ServerMessage::RoundInit { .. } => {}
            ServerMessage::SessionEnd { .. } => return Ok(turns),
            m => return Err(unexpected(m)),
        }
        let mut msg = c.recv()?;
        loop {
            match msg {
                ServerMessage::Turn { .. } => {
                    let t = Instant::now();
                    c.send(&noop)?;
                    msg = c.recv()?;
                    if let Some(h) = timings.as_deref_mut() {
                        h.saturating_record(t.elapsed().as_nanos().min(u64::MAX as u128) as u64);
                    }
                    turns += 1;
                }
                ServerMessage::RoundEnd { .. } => break,
                m => return Err(unexpected(m)),
            }
        }
    }
}

/// Runs the latency benchmark on `instance` of `catalog`: one session of
/// `rounds` rounds alone (latency), then `sessions` at once (throughput).
pub fn latency(
    catalog: Catalog,
    instance: &str,
    rounds: u64,
    sessions: usize,
) -> Result<LatencyReport, BenchError> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()?;
    let cfg = Config {
        port: 0,
        rounds,
        ..Config::default()
    };
    let running = rt.block_on(relplan_server::start(cfg, catalog))?;
    let addr = running.addr;
    // Nanoseconds from 1 to the clients' 60 s read timeout, to three
    // significant figures, as latency percentiles are usually given.
    let mut timings = Histogram::<u64>::new_with_bounds(1, 60_000_000_000, 3)
        .expect("the bounds and precision are valid");
    let alone = noop_client(addr, instance, Some(&mut timings));
    let t0 = Instant::now();
    let handles: Vec<_> = (0..sessions)
        .map(|_| {
            let inst = instance.to_string();
            std::thread::spawn(move || noop_client(addr, &inst, None))
        })
        .collect();
    let mut total = 0;
    let mut failed = alone.err();
    for h in handles {
        match h.join() {
            Ok(Ok(n)) => total += n,
            Ok(Err(e)) => failed = failed.or(Some(e)),
            Err(_) => failed = failed.or(Some(BenchError::Panicked)),
        }
    }
    let secs = t0.elapsed().as_secs_f64();
    rt.block_on(running.shutdown(Duration::from_millis(100)));
    if let Some(e) = failed {
        return Err(e);
    }
    let us = |ns: u64| ns as f64 / 1e3;
    Ok(LatencyReport {
        instance: instance.into(),
        turns: timings.len(),
        p50_us: us(timings.value_at_quantile(0.5)),
        p99_us: us(timings.value_at_quantile(0.99)),
        max_us: us(timings.max()),
        sessions,
        concurrent_turns_per_second: if secs > 0.0 { total as f64 / secs } else { 0.0 },
        concurrent_seconds: secs,
    })
}
