//! Many copies of an instance stepped together, on rayon's pool.

use super::*;

/// The simulators of a vector environment, one per stepping thread.
struct Sims<'t>(Vec<Simulator<'t>>);

self_cell::self_cell!(
    /// A task and the simulators that read it.
    struct VecLoaded {
        owner: GroundTask,
        #[not_covariant]
        dependent: Sims,
    }
);

/// `v` (n rows of `row` values) in chunks of `per` rows: as many chunks as
/// there are groups of copies, empty ones too when a row is empty (slice
/// `chunks` would give none and drop the copies).
fn rows_mut<T>(v: &mut [T], row: usize, per: usize, n: usize) -> Vec<&mut [T]> {
    let mut out = Vec::with_capacity(n.div_ceil(per));
    let mut rest = v;
    for k in 0..n.div_ceil(per) {
        let take = (per.min(n - k * per)) * row;
        let (head, tail) = rest.split_at_mut(take);
        out.push(head);
        rest = tail;
    }
    out
}

fn rows<T>(v: &[T], row: usize, per: usize, n: usize) -> Vec<&[T]> {
    (0..n.div_ceil(per))
        .map(|k| &v[k * per * row..(per * (k + 1)).min(n) * row])
        .collect()
}

/// Steps the copies of one chunk (see [`VecEnv::step`]).
#[allow(clippy::too_many_arguments)]
fn step_copies(
    task: &GroundTask,
    sim: &mut Simulator<'_>,
    states: &mut [f64],
    actions: &[f64],
    rngs: &mut [SimRng],
    t: &mut [u64],
    ended: &mut [bool],
    rewards: &mut [f64],
    term: &mut [u8],
    trunc: &mut [u8],
) -> Result<(), String> {
    let ns = task.state.len();
    let na = task.actions.len();
    for i in 0..rngs.len() {
        let state = &mut states[i * ns..(i + 1) * ns];
        if ended[i] {
            state.copy_from_slice(&task.init);
            t[i] = 0;
            ended[i] = false;
            continue;
        }
        let acts = &actions[i * na..(i + 1) * na];
        let (reward, done_t, broken) =
            advance(task, sim, state, acts, &mut rngs[i]).map_err(|e| e.to_string())?;
        rewards[i] = reward;
        t[i] += 1;
        let done_h = broken || task.horizon.is_some_and(|h| t[i] >= h);
        term[i] = u8::from(done_t);
        trunc[i] = u8::from(done_h);
        ended[i] = done_t || done_h;
    }
    Ok(())
}

/// Copies per stepping thread below which one thread steps them all
/// (handing work to the pool costs about what stepping a few dozen copies
/// does).
const COPIES_PER_THREAD: usize = 64;

/// `num_envs` copies of one instance stepped together (the Rust side of
/// `relplan.RDDLVecEnv`). States and actions cross as flat buffers of
/// little-endian f64 (`bytes`), one row per copy, which numpy reads with
/// `frombuffer` (so the package needs no array crate for this). Each copy
/// has its own random stream; a copy whose episode ended is reset by the
/// next `step` (Gymnasium's next-step autoreset), which then ignores its
/// actions and reports reward 0. The copies are stepped on up to as many
/// threads as there are cores (one per 64 copies), each with a simulator of
/// its own; the results do not depend on the number of threads.
#[pyclass(unsendable, module = "relplan._relplan")]
pub struct VecEnv {
    loaded: VecLoaded,
    n: usize,
    states: Vec<f64>,
    actions: Vec<f64>,
    rngs: Vec<SimRng>,
    t: Vec<u64>,
    ended: Vec<bool>,
    count_non_bool: bool,
}

fn f64_bytes<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, pyo3::types::PyBytes> {
    pyo3::types::PyBytes::new_with(py, v.len() * 8, |b| {
        for (chunk, x) in b.chunks_exact_mut(8).zip(v) {
            chunk.copy_from_slice(&x.to_le_bytes());
        }
        Ok(())
    })
    .expect("writing into a new bytes object cannot fail")
}

#[pymethods]
impl VecEnv {
    #[new]
    #[pyo3(signature = (files, instance=None, num_envs=1, enforce_action_count_non_bool=true))]
    fn new(
        py: Python<'_>,
        files: Vec<PathBuf>,
        instance: Option<String>,
        num_envs: usize,
        enforce_action_count_non_bool: bool,
    ) -> PyResult<VecEnv> {
        if num_envs == 0 {
            return Err(pyo3::exceptions::PyValueError::new_err(
                "num_envs must be at least 1",
            ));
        }
        let task = load_task(py, files, instance, false)?;
        let states = task.init.repeat(num_envs);
        let actions = task.noop().repeat(num_envs);
        let base = entropy();
        Ok(VecEnv {
            loaded: VecLoaded::new(task, |t| {
                let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
                let threads = cores.min(num_envs.div_ceil(COPIES_PER_THREAD)).max(1);
                Sims((0..threads).map(|_| Simulator::new(t)).collect())
            }),
            n: num_envs,
            states,
            actions,
            rngs: (0..num_envs as u64)
                .map(|i| rng(base.wrapping_add(i)))
                .collect(),
            t: vec![0; num_envs],
            ended: vec![false; num_envs],
            count_non_bool: enforce_action_count_non_bool,
        })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.n
    }

    /// Resets every copy; `seed` seeds copy i with `seed + i`. Returns the
    /// states (num_envs rows of the state fluents, as bytes).
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> Bound<'py, pyo3::types::PyBytes> {
        if let Some(s) = seed {
            for (i, r) in self.rngs.iter_mut().enumerate() {
                *r = rng(s.wrapping_add(i as u64));
            }
        }
        let init = &self.loaded.borrow_owner().init;
        for row in self.states.chunks_exact_mut(init.len().max(1)) {
            row.copy_from_slice(init);
        }
        self.t.fill(0);
        self.ended.fill(false);
        f64_bytes(py, &self.states)
    }

    /// One step of every copy under `actions` (num_envs rows of the action
    /// fluents, as bytes of f64): (states, rewards, terminated, truncated),
    /// the flags as bytes of 0 and 1.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &[u8],
    ) -> PyResult<(
        Bound<'py, pyo3::types::PyBytes>,
        Bound<'py, pyo3::types::PyBytes>,
        Bound<'py, pyo3::types::PyBytes>,
        Bound<'py, pyo3::types::PyBytes>,
    )> {
        if actions.len() != self.actions.len() * 8 {
            return Err(InvalidActionError::new_err(format!(
                "expected {} actions ({} copies of {}), got {} values",
                self.actions.len(),
                self.n,
                self.actions.len() / self.n,
                actions.len() / 8
            )));
        }
        for (a, chunk) in self.actions.iter_mut().zip(actions.chunks_exact(8)) {
            *a = f64::from_le_bytes(chunk.try_into().expect("8 bytes"));
        }
        let n = self.n;
        let VecEnv {
            loaded,
            states,
            actions,
            rngs,
            t,
            ended,
            count_non_bool,
            ..
        } = self;
        let mut rewards = vec![0.0; n];
        let mut term = vec![0u8; n];
        let mut trunc = vec![0u8; n];
        let work = AssertSend((
            loaded,
            states,
            actions,
            rngs,
            t,
            ended,
            &mut rewards,
            &mut term,
            &mut trunc,
        ));
        let count_non_bool = *count_non_bool;
        py.detach(move || -> Result<(), String> {
            let (loaded, states, actions, rngs, t, ended, rewards, term, trunc) = work.into_inner();
            loaded.with_dependent_mut(|task, sims| {
                let ns = task.state.len();
                let na = task.actions.len();
                // Every copy's actions are checked before any copy steps, so
                // a refused step changes nothing.
                for (i, acts) in actions.chunks_exact(na.max(1)).enumerate().take(n) {
                    check_nondef(task, acts, count_non_bool)
                        .map_err(|e| format!("copy {i}: {e}"))?;
                }
                // The copies in as many contiguous chunks as there are
                // simulators, one thread each.
                let per = n.div_ceil(sims.0.len());
                let chunks = sims
                    .0
                    .iter_mut()
                    .zip(rows_mut(states, ns, per, n))
                    .zip(rows(actions, na, per, n))
                    .zip(rngs.chunks_mut(per))
                    .zip(t.chunks_mut(per))
                    .zip(ended.chunks_mut(per))
                    .zip(rewards.chunks_mut(per))
                    .zip(term.chunks_mut(per))
                    .zip(trunc.chunks_mut(per));
                // rayon's pool keeps its threads between steps (a thread
                // started per step would cost as much as the step).
                let jobs: Vec<_> = chunks
                    .map(|((((((((sim, st), ac), rg), tt), en), rw), te), tr)| {
                        AssertSend((sim, st, ac, rg, tt, en, rw, te, tr))
                    })
                    .collect();
                let mut results: Vec<Result<(), String>> = Vec::new();
                if jobs.len() == 1 {
                    for job in jobs {
                        let (sim, st, ac, rg, tt, en, rw, te, tr) = job.into_inner();
                        results.push(step_copies(task, sim, st, ac, rg, tt, en, rw, te, tr));
                    }
                } else {
                    use rayon::prelude::*;
                    results = jobs
                        .into_par_iter()
                        .map(|job| {
                            let (sim, st, ac, rg, tt, en, rw, te, tr) = job.into_inner();
                            step_copies(task, sim, st, ac, rg, tt, en, rw, te, tr)
                        })
                        .collect();
                }
                results.into_iter().collect::<Result<(), String>>()
            })
        })
        .map_err(InvalidActionError::new_err)?;
        Ok((
            f64_bytes(py, &self.states),
            f64_bytes(py, &rewards),
            pyo3::types::PyBytes::new(py, &term),
            pyo3::types::PyBytes::new(py, &trunc),
        ))
    }

    /// The grounded task.
    fn task(&self) -> Task {
        Task {
            task: self.loaded.borrow_owner().clone(),
        }
    }
}
