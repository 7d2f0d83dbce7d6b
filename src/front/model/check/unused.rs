//! The unused-declaration warnings.

use super::*;

pub(super) fn unused_warnings(dm: &DomainModel, facts: &DomainFacts, diags: &mut Diagnostics) {
    for v in &dm.ast.pvariables {
        let Some(id) = dm.pvar_id(&v.name.name) else {
            continue;
        };
        if facts.used_pvars.contains(&id) {
            continue;
        }
        let sig = dm.pvar(id);
        let (code, msg, help) = match sig.kind {
            FluentKind::NonFluent => (
                Code::UnusedNonFluent,
                format!("non-fluent `{}` is never used", sig.name),
                "remove it, or use it in a cpf, the reward or a constraint",
            ),
            FluentKind::Action => (
                Code::UnusedAction,
                format!("action fluent `{}` is never used", sig.name),
                "an action that nothing reads has no effect; remove it or use it in a cpf",
            ),
            FluentKind::State => (
                Code::StateNeverRead,
                format!("state fluent `{}` is never read", sig.name),
                "nothing depends on it: not the reward, no cpf and no constraint",
            ),
            _ => continue,
        };
        diags.push(
            Diagnostic::new(code, v.name.span, msg)
                .with_label("declared here")
                .with_help(help),
        );
    }
    for t in &dm.ast.types {
        let Some(id) = dm.type_id(&t.name.name) else {
            continue;
        };
        if !facts.used_types.contains(&id) {
            diags.push(
                Diagnostic::new(
                    Code::UnusedType,
                    t.name.span,
                    format!("type `{}` is never used", t.name.name),
                )
                .with_label("declared here")
                .with_help("no pvariable, quantifier or subtype refers to it"),
            );
        }
    }
}
