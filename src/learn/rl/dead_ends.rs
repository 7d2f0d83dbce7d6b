//! Dead-end avoidance (Alg. 5): the risks of a planned action, and what
//! the agent learns where the episode ends in a dead end.

use super::*;

impl<'t> Agent<'t> {
    /// Dead-end avoidance's check of a planned action (Alg. 5): the risk
    /// of each dangerous literal it may bring about, counting an outcome
    /// when no plan leads on from it. Returns the literals whose risk is
    /// above what the library accepts, with their risks.
    pub(super) fn risks(
        &mut self,
        s: &[f64],
        a: usize,
        steps_left: u64,
        rng: &mut SimRng,
    ) -> Result<Vec<(Lit, f64)>, RlError> {
        if self.dangerous.is_empty() {
            return Ok(Vec::new());
        }
        let ns = nstate(&self.v.codec.literals(s));
        let outcomes = relplan_front::ndr::semantics::transition(
            &self.rules,
            &ns,
            &self.v.atoms[a],
            &self.v.objects,
        );
        let mut risk: BTreeMap<Lit, f64> = BTreeMap::new();
        for (p, next) in outcomes {
            let mut s2 = s.to_vec();
            for (atom, &i) in &self.v.fluent_of {
                s2[i] = next.contains(atom) as u8 as f64;
            }
            let new: Vec<Lit> = self
                .dangerous
                .keys()
                .copied()
                .filter(|&(v, x)| (s2[v] != 0.0) == x && (s[v] != 0.0) != x)
                .collect();
            if new.is_empty() {
                continue;
            }
            let b = self.model()?.belief_of(&s2);
            let (plan, _, _) = self.plan(&b, steps_left.saturating_sub(1), &[], rng)?;
            if plan.is_empty() {
                for l in new {
                    *risk.entry(l).or_default() += p;
                }
            }
        }
        Ok(risk
            .into_iter()
            .filter(|(l, r)| *r > self.dangerous.get(l).copied().unwrap_or(0.0) + 1e-12)
            .collect())
    }

    /// Whether exploring `a` in `s` is too risky: its rule gives a
    /// dangerous literal with a probability the library does not accept.
    pub(super) fn too_risky(&mut self, s: &[f64], a: usize) -> Result<bool, RlError> {
        if self.dangerous.is_empty() {
            return Ok(false);
        }
        let dangerous = self.dangerous.clone();
        let m = self.model()?;
        let b = m.belief_of(s);
        m.set_start(&b)?;
        let Some(g) = m.sure_cover(a) else {
            return Ok(false);
        };
        let g = &m.ground_rules()[g];
        Ok(g.impacts.iter().any(|&(v, on, off)| {
            [(true, on), (false, off)].iter().any(|&(x, p)| {
                p > 0.0
                    && (b[v] != 0.0) != x
                    && dangerous.get(&(v, x)).is_some_and(|&d| p >= d.max(1e-12))
            })
        }))
    }

    /// The episode ends at a dead end in `s`; with dead-end avoidance the
    /// agent learns from it.
    pub(super) fn dead_end(
        &mut self,
        e: &mut Episode,
        s: &[f64],
        steps_left: u64,
        rng: &mut SimRng,
    ) -> Result<(), RlError> {
        e.dead_end = true;
        if self.cfg.dead_ends {
            self.learn_dead_end(s, steps_left, rng)?;
        }
        Ok(())
    }

    /// After a dead end in `s`: the literals an excuse would change become
    /// dangerous, in the value they have in `s`, with risk 0.
    pub(super) fn learn_dead_end(
        &mut self,
        s: &[f64],
        steps_left: u64,
        rng: &mut SimRng,
    ) -> Result<(), RlError> {
        if let Some((e, _)) = self.excuse(s, steps_left.max(2), rng)? {
            let (v, x) = e.literal;
            if v < self.task.state.len() {
                let l = (v, !x);
                tracing::debug!(
                    "rl: dead end; {} is dangerous",
                    excuse::literal_text(self.model()?, l)
                );
                self.dangerous.entry(l).or_insert(0.0);
            }
        }
        Ok(())
    }
}
