//! How well the agent knows each action: the relational count k(s, a) of
//! Eq. 4.1, per rule and per default rule.

use super::*;

/// The relational counts of a rule set over the experiences: per rule
/// (by index), and per action symbol for the default rule and for objects
/// no per-object rule covers. An experience counts once for each part of
/// its effect ([`relplan_front::ndr::semantics::parts`]): a rule that describes
/// what an action does to each object counts every object it covered.
#[derive(Default)]
pub(super) struct Counts {
    pub(super) per_rule: BTreeMap<usize, usize>,
    pub(super) default_per_action: BTreeMap<String, usize>,
    pub(super) each_default_per_action: BTreeMap<String, usize>,
}

/// Whether a rule says its action changes nothing (outcomes other than
/// no change are less than 1% likely).
pub(super) fn does_nothing(r: &relplan_front::ndr::NdrRule) -> bool {
    r.outcomes
        .iter()
        .all(|o| o.prob < 0.01 || matches!(o.kind, relplan_front::ndr::OutcomeKind::NoChange))
}

/// A state as a set key.
pub(super) fn bits(s: &[f64]) -> Vec<u64> {
    s.iter().map(|x| x.to_bits()).collect()
}

pub(super) fn nstate(lits: &[String]) -> NState {
    lits.iter().map(|l| experience::literal_atom(l)).collect()
}

impl Counts {
    pub(super) fn new(
        rules: &RuleFile,
        exps: &[Experience],
        objects: &[String],
        zeta: usize,
    ) -> Counts {
        let mut c = Counts::default();
        for e in exps {
            c.add(rules, e, objects, zeta);
        }
        c
    }

    /// Counts `e` for the rules that cover it. A refusal counts `zeta`
    /// times toward a rule that says the action does nothing: the world
    /// has said for certain what the rule says, and trying it ζ times
    /// would only say it again.
    pub(super) fn add(
        &mut self,
        rules: &RuleFile,
        e: &Experience,
        objects: &[String],
        zeta: usize,
    ) {
        let a = experience::literal_atom(&e.action);
        for p in parts(rules, &nstate(&e.state), &a, objects) {
            let per_action = match p {
                Part::Rule(i) => {
                    let w = if e.refused && does_nothing(&rules.rules[i]) {
                        zeta
                    } else {
                        1
                    };
                    *self.per_rule.entry(i).or_default() += w;
                    continue;
                }
                Part::Default => &mut self.default_per_action,
                Part::EachDefault => &mut self.each_default_per_action,
            };
            *per_action.entry(a.0.clone()).or_default() += 1;
        }
    }

    /// The experiences of one part's rule.
    pub(super) fn part(&self, p: Part, symbol: &str) -> usize {
        match p {
            Part::Rule(i) => self.per_rule.get(&i).copied().unwrap_or(0),
            Part::Default => self.default_per_action.get(symbol).copied().unwrap_or(0),
            Part::EachDefault => self
                .each_default_per_action
                .get(symbol)
                .copied()
                .unwrap_or(0),
        }
    }

    /// k(s, a) of Eq. 4.1 for the rules that give the parts of action
    /// `symbol`'s effect ([`parts`]): the experiences of the rule that
    /// covers (s, a); with per-object rules, of the least known of them.
    pub(super) fn get(&self, parts: &[Part], symbol: &str) -> usize {
        parts
            .iter()
            .map(|&p| self.part(p, symbol))
            .min()
            .unwrap_or(0)
    }

    /// [`Counts::get`] over the parts a learned rule gives, leaving out
    /// default ones (`usize::MAX` when there are none).
    pub(super) fn get_rules(&self, parts: &[Part], symbol: &str) -> usize {
        parts
            .iter()
            .filter(|p| matches!(p, Part::Rule(_)))
            .map(|&p| self.part(p, symbol))
            .min()
            .unwrap_or(usize::MAX)
    }
}

/// The sum of log-probabilities of the experiences under `rules`, each
/// floored at 1e-10: how well a rule set explains the data, for comparing
/// rule alternatives with the learned rules.
pub(super) fn log_likelihood(rules: &RuleFile, exps: &[Experience]) -> f64 {
    exps.iter()
        .map(|e| crate::rules_probability(rules, e).max(1e-10).ln())
        .sum()
}
