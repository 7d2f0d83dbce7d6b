//! rddlsim's grammar (`src/rddl/parser/rddl.cup` at rddlsim 97684e1), read
//! production by production: each alternative has a snippet that uses it,
//! and relplan reads every one of them as rddlsim does, except the RDDL2
//! struct constructs, which it refuses with a diagnostic that names them
//! (E0122). Expression productions are checked for their tree in
//! `syntax.rs` (precedence) and for their meaning in the task tests.

use relplan_front::diag::Code;
use relplan_front::frontend::check_texts;
use relplan_front::model::CheckOptions;

/// How relplan must take a snippet.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Want {
    /// Parses and checks without errors.
    Reads,
    /// Refused with E0122, naming the construct.
    Refused(&'static str),
}
use Want::*;

/// A domain around `x' = X;` (real), `l' = L;` (enum) and `b' = B;`
/// (bool), with `TYPES`, `PVARS` and `SECTIONS` spliced in; a non-fluents
/// block and an instance follow unless `BLOCKS` replaces them.
fn file(parts: &[(&str, &str)]) -> String {
    let get = |k: &str, default: &str| -> String {
        parts
            .iter()
            .find(|(n, _)| *n == k)
            .map_or(default.to_string(), |(_, v)| v.to_string())
    };
    let blocks = get(
        "BLOCKS",
        "non-fluents nf { domain = d; objects { obj : {o1, o2}; }; non-fluents { W(o1) = 2; }; }
         instance i { domain = d; non-fluents = nf; init-state { s(o1); }; max-nondef-actions = 1; horizon = 5; discount = 1.0; }",
    );
    format!(
        "domain d {{
            {req}
            types {{ obj : object; sub : obj; lvl : {{@lo, @hi}}; {types} }};
            pvariables {{
                K : {{ non-fluent, real, default = 1.0 }};
                W(obj) : {{ non-fluent, int, default = 0 }};
                s(obj) : {{ state-fluent, bool, default = false }};
                l : {{ state-fluent, lvl, default = @lo }};
                x : {{ state-fluent, real, default = 0.0 }};
                b : {{ state-fluent, bool, default = false }};
                a(obj) : {{ action-fluent, bool, default = false }};
                {pvars}
            }};
            {cpfs_kw} {{ s'(?o) = a(?o); l' = {l}; x' = {x}; b' = {b}; {cpfs} }};
            reward = sum_{{?o : obj}} [s(?o)];
            {sections}
        }}
        {blocks}",
        req = get("REQ", "requirements = { reward-deterministic };"),
        types = get("TYPES", ""),
        pvars = get("PVARS", ""),
        cpfs_kw = get("CPFS", "cpfs"),
        l = get("L", "l"),
        x = get("X", "x"),
        b = get("B", "b"),
        cpfs = get("MORE_CPFS", ""),
        sections = get("SECTIONS", ""),
    )
}

fn x(e: &str) -> String {
    file(&[("X", e)])
}
fn b(e: &str) -> String {
    file(&[("B", e)])
}
fn blocks(text: &str) -> String {
    file(&[("BLOCKS", text)])
}

const NF: &str =
    "non-fluents nf { domain = d; objects { obj : {o1, o2}; }; non-fluents { W(o1) = 2; }; }";

/// Every production of rddl.cup, by nonterminal and alternative, with a
/// snippet that uses it.
fn productions() -> Vec<(&'static str, String, Want)> {
    let mut v: Vec<(&'static str, String, Want)> = vec![
        // RDDL_BLOCK: blocks in any order and number.
        ("RDDL_BLOCK domain nonfluents instance", file(&[]), Reads),
        (
            "RDDL_BLOCK instance before domain",
            format!(
                "instance i {{ domain = d; non-fluents = nf; horizon = 5; discount = 1.0; }}\n{}",
                file(&[("BLOCKS", NF)])
            ),
            Reads,
        ),
        // DOMAIN_BLOCK: with and without the requirements section.
        ("DOMAIN_BLOCK without requirements", file(&[("REQ", "")]), Reads),
        // REQ_SECTION: four alternatives.
        ("REQ_SECTION requirements = { list };", file(&[("REQ", "requirements = { concurrent, reward-deterministic };")]), Reads),
        ("REQ_SECTION requirements = { };", file(&[("REQ", "requirements = { };")]), Reads),
        ("REQ_SECTION requirements { list };", file(&[("REQ", "requirements { concurrent };")]), Reads),
        ("REQ_SECTION requirements { };", file(&[("REQ", "requirements { };")]), Reads),
        // DOMAIN_LIST: every section, objects in the domain (RDDL2).
        ("DOMAIN_LIST state-action-constraints", file(&[("SECTIONS", "state-action-constraints { K >= 0; };")]), Reads),
        ("STATE_CONS_SECTION empty", file(&[("SECTIONS", "state-action-constraints { };")]), Reads),
        ("DOMAIN_LIST action-preconditions", file(&[("SECTIONS", "action-preconditions { forall_{?o : obj} [a(?o) => ~s(?o)]; };")]), Reads),
        ("ACTION_PRECOND_SECTION empty", file(&[("SECTIONS", "action-preconditions { };")]), Reads),
        ("DOMAIN_LIST state-invariants", file(&[("SECTIONS", "state-invariants { K > 0; };")]), Reads),
        ("STATE_INVARIANT_SECTION empty", file(&[("SECTIONS", "state-invariants { };")]), Reads),
        (
            "DOMAIN_LIST objects (RDDL2)",
            file(&[
                ("TYPES", "color : object;"),
                ("PVARS", "RED(color) : { non-fluent, bool, default = false };"),
                ("SECTIONS", "objects { color : {red, green}; };"),
                ("X", "x + RED($red)"),
            ]),
            Reads,
        ),
        // TYPE_DEF: six alternatives.
        ("TYPE_DEF ident : object", file(&[("TYPES", "t2 : object;")]), Reads),
        ("TYPE_DEF ident : superclass", file(&[("TYPES", "t2 : sub;")]), Reads),
        ("TYPE_DEF ident : { enum list }", file(&[("TYPES", "t2 : {@a, @b, @c};")]), Reads),
        ("TYPE_DEF ident : { @min .. @max }", file(&[("TYPES", "t2 : {@1 .. @4};"), ("PVARS", "n : { state-fluent, t2, default = @2 };"), ("MORE_CPFS", "n' = @4;")]), Reads),
        ("TYPE_DEF ident : [ type ] < ? : type >", file(&[("TYPES", "vec : [obj] <? : real>;")]), Refused("struct type")),
        ("TYPE_DEF ident : < members >", file(&[("TYPES", "pair : <first : real, second : int>;")]), Refused("struct type")),
        // RANGE_CONST (defaults, non-fluent and init-state values).
        ("RANGE_CONST true / false", file(&[("PVARS", "T1 : { non-fluent, bool, default = true }; T2 : { non-fluent, bool, default = false };")]), Reads),
        ("RANGE_CONST double, - double", file(&[("PVARS", "T1 : { non-fluent, real, default = 0.5 }; T2 : { non-fluent, real, default = -0.5 };")]), Reads),
        ("RANGE_CONST pos-inf, neg-inf", file(&[("PVARS", "T1 : { non-fluent, real, default = pos-inf }; T2 : { non-fluent, real, default = neg-inf };")]), Reads),
        ("RANGE_CONST int, - int", file(&[("PVARS", "T1 : { non-fluent, int, default = 3 }; T2 : { non-fluent, int, default = -3 };")]), Reads),
        ("RANGE_CONST ident, $ident (objects)", file(&[("PVARS", "T1 : { non-fluent, obj, default = o1 }; T2 : { non-fluent, obj, default = $o2 };")]), Reads),
        ("RANGE_CONST enum value", file(&[("PVARS", "T1 : { non-fluent, lvl, default = @hi };")]), Reads),
        ("RANGE_CONST < struct >", file(&[("PVARS", "T1 : { non-fluent, real, default = <? : 0.0> };")]), Refused("struct constant")),
        ("RANGE_CONST ( < struct > )", file(&[("PVARS", "T1 : { non-fluent, real, default = (<a : 1.0, b : 2.0>) };")]), Refused("struct constant")),
        ("RANGE_CONST [ < struct > ]", file(&[("PVARS", "T1 : { non-fluent, real, default = [<? : 0.0>] };")]), Refused("struct constant")),
        // PARAM_LIST and TYPE_SPEC: no parameters, parameters of object,
        // enum and built-in types.
        ("PARAM_LIST ( types ) :", file(&[("PVARS", "T1(obj, lvl) : { non-fluent, real, default = 0.0 };")]), Reads),
        // PVAR_DEF: eight alternatives.
        ("PVAR_DEF interm-fluent with level", file(&[("PVARS", "im : { interm-fluent, real, level = 1 };"), ("MORE_CPFS", "im = K;")]), Reads),
        ("PVAR_DEF interm-fluent without level", file(&[("PVARS", "im : { interm-fluent, real };"), ("MORE_CPFS", "im = K;")]), Reads),
        ("PVAR_DEF derived-fluent with level", file(&[("PVARS", "df : { derived-fluent, bool, level = 1 };"), ("MORE_CPFS", "df = b;")]), Reads),
        ("PVAR_DEF derived-fluent without level", file(&[("PVARS", "df : { derived-fluent, bool };"), ("MORE_CPFS", "df = b;")]), Reads),
        ("PVAR_DEF observ-fluent", file(&[("PVARS", "ob : { observ-fluent, bool };"), ("MORE_CPFS", "ob = b;")]), Reads),
        // CPF_HEADER: cpfs and cdfs.
        ("CPF_HEADER cdfs", file(&[("CPFS", "cdfs")]), Reads),
        // PVAR_INST_DEF: six alternatives (in init-state and non-fluents).
        (
            "PVAR_INST_DEF p(args); p; ~p(args); ~p; p(args) = v; p = v;",
            blocks(
                "non-fluents nf { domain = d; objects { obj : {o1, o2}; }; non-fluents { W(o1) = 2; K = 3.0; }; }
                 instance i { domain = d; non-fluents = nf; init-state { s(o1); ~s(o2); b; ~c; x = 1.0; l = @hi; }; max-nondef-actions = 1; horizon = 5; discount = 1.0; }",
            )
            .replace("a(obj) : {", "c : { state-fluent, bool, default = true }; a(obj) : {")
            .replace("b' = b;", "b' = b; c' = c;"),
            Reads,
        ),
        // OBJECT_CONST_LIST and LCONST: plain and `$` objects, enum values.
        (
            "OBJECT_CONST_LIST ident, $ident",
            blocks(
                "non-fluents nf { domain = d; objects { obj : {o1, $o2}; }; non-fluents { W($o2) = 2; }; }
                 instance i { domain = d; non-fluents = nf; horizon = 5; discount = 1.0; }",
            ),
            Reads,
        ),
        ("LCONST enum value", file(&[("PVARS", "L2(lvl) : { non-fluent, real, default = 0.0 };"), ("X", "L2(@lo)")]), Reads),
        // TERM: variable, nested fluent, enum value, `$` object.
        ("TERM var / pvar / enum / $obj", file(&[("PVARS", "L2(lvl, obj) : { non-fluent, real, default = 0.0 };"), ("X", "sum_{?o : obj} [L2(l, ?o) + L2(@hi, $o1)]")]), Reads),
        // PVAR_EXPR: plain and with arguments; member access (RDDL2).
        // MEMBER_LIST: `.` and a PTERM (a variable, a bracketed fluent, an
        // enum value or a `$` object).
        ("PVAR_EXPR p.member", x("x.@first"), Refused("member access")),
        ("PVAR_EXPR p(args).member", x("sum_{?o : obj} [W(?o).$o1]"), Refused("member access")),
        ("PVAR_EXPR p.(pvar)", x("x.(K)"), Refused("member access")),
        ("PVAR_EXPR p.default", x("x.default"), Refused("member access")),
        // EXPR: every alternative.
        ("EXPR ( e ) and [ e ]", x("(x + [K])"), Reads),
        ("EXPR ident [ expr list ] (functions)", x("max[x, K] + abs[x] + pow[x, 2]"), Reads),
        ("EXPR true / false", b("true | false"), Reads),
        ("EXPR == ~= > >= < <=", b("(x == K) | (x ~= K) | (x > K) | (x >= K) | (x < K) | (x <= K)"), Reads),
        ("EXPR ~ ^ & | => <=>", b("(~b ^ b) | (b & b) | (b => b) | (b <=> b)"), Reads),
        ("EXPR forall_ exists_", b("forall_{?o : obj} [s(?o)] | exists_{?o : obj, ?p : obj} [s(?o) ^ s(?p)]"), Reads),
        ("EXPR integer, double, + e, - e", x("1 + 2.5 + (+x) + (-x)"), Reads),
        ("EXPR * / + -", x("x * K / 2 + K - 1"), Reads),
        ("EXPR ident_{ typed vars } e (sum, prod, min, max)", x("sum_{?o : obj} [W(?o)] + prod_{?o : obj} [W(?o)] + min_{?o : obj} [W(?o)] + max_{?o : obj} [W(?o)]"), Reads),
        ("EXPR if ( b ) then e else e", x("if (b) then 1.0 else 2.0"), Reads),
        ("EXPR switch ( term ) { case ..., default : e }", x("switch (l) { case @lo : 1.0, default : 2.0 }"), Reads),
        ("EXPR $ident (object constant)", b("exists_{?o : obj} [?o == $o1]"), Reads),
        ("EXPR enum value", b("l == @hi"), Reads),
        ("EXPR < struct expr list > (vector)", x("<@a : 1.0, @b : x>"), Refused("vector expression")),
        // Distributions.
        ("EXPR Bernoulli", b("Bernoulli(0.3)"), Reads),
        ("EXPR DiracDelta / KronDelta", file(&[("X", "DiracDelta(x)"), ("B", "KronDelta(b)")]), Reads),
        ("EXPR Uniform / Normal / Exponential", x("Uniform(0, 1) + Normal(0, 1) + Exponential(2.0)"), Reads),
        ("EXPR Poisson / Weibull / Gamma", x("Poisson(2.0) + Weibull(1.0, 2.0) + Gamma(2.0, 1.0)"), Reads),
        ("EXPR Discrete ( type, cases )", file(&[("L", "Discrete(lvl, @lo : 0.3, @hi : 0.7)")]), Reads),
        ("LCONST_CASE_LIST label : otherwise", file(&[("L", "Discrete(lvl, @lo : 0.3, @hi : otherwise)")]), Reads),
        (
            "EXPR Multinomial / Dirichlet",
            file(&[
                ("PVARS", "cnt(lvl) : { state-fluent, int, default = 0 }; shr(lvl) : { state-fluent, real, default = 0.0 };"),
                ("MORE_CPFS", "cnt'(?v) = Multinomial(lvl, 5, @lo : 0.5, @hi : 0.5); shr'(?v) = Dirichlet(lvl, 1.0);"),
            ]),
            Reads,
        ),
        // CASE_DEF: case and default.
        ("CASE_DEF case term : e / default : e", file(&[("L", "switch (l) { case @lo : @hi, case @hi : @lo }")]), Reads),
        // NONFLUENT_BLOCK: with braces and objects, and without either.
        ("NONFLUENT_BLOCK domain objects non-fluents { }", file(&[]), Reads),
        (
            "NONFLUENT_BLOCK domain non-fluents list ;",
            blocks(
                "non-fluents nf { domain = d; non-fluents K = 3.0; ; }
                 instance i { domain = d; non-fluents = nf; objects { obj : {o1, o2}; }; horizon = 5; discount = 1.0; }",
            ),
            Reads,
        ),
        // INSTANCE_BLOCK: the 2018 alternatives with the instance's own
        // non-fluents, and `terminal = e;`.
        (
            "INSTANCE_BLOCK objects non-fluents { } init-state horizon discount (IPC 2018)",
            blocks("instance i { domain = d; objects { obj : {o1, o2}; }; non-fluents { W(o1) = 2; }; init-state { s(o1); }; horizon = 5; discount = 1.0; }"),
            Reads,
        ),
        (
            "INSTANCE_BLOCK ... terminal = e; discount",
            blocks("instance i { domain = d; objects { obj : {o1, o2}; }; non-fluents { W(o1) = 2; }; init-state { s(o1); }; terminal = b; discount = 1.0; }"),
            Reads,
        ),
        ("HORIZON_SPEC horizon = pos-inf", blocks(&format!("{NF} instance i {{ domain = d; non-fluents = nf; horizon = pos-inf; discount = 0.9; }}")), Reads),
        ("HORIZON_SPEC horizon = terminate-when ( e )", blocks(&format!("{NF} instance i {{ domain = d; non-fluents = nf; horizon = terminate-when (b); discount = 1.0; }}")), Reads),
        ("POS_INT_TYPE_OR_POS_INF max-nondef-actions = pos-inf", blocks(&format!("{NF} instance i {{ domain = d; non-fluents = nf; max-nondef-actions = pos-inf; horizon = 5; discount = 1.0; }}")), Reads),
    ];
    // INSTANCE_BLOCK's sixteen alternatives before the 2018 ones: each of
    // non-fluents = name, objects, init-state and max-nondef-actions
    // present or not (domain, horizon and discount always are).
    const ALTS: [&str; 16] = [
        "INSTANCE_BLOCK 0000",
        "INSTANCE_BLOCK 0001",
        "INSTANCE_BLOCK 0010",
        "INSTANCE_BLOCK 0011",
        "INSTANCE_BLOCK 0100",
        "INSTANCE_BLOCK 0101",
        "INSTANCE_BLOCK 0110",
        "INSTANCE_BLOCK 0111",
        "INSTANCE_BLOCK 1000",
        "INSTANCE_BLOCK 1001",
        "INSTANCE_BLOCK 1010",
        "INSTANCE_BLOCK 1011",
        "INSTANCE_BLOCK 1100",
        "INSTANCE_BLOCK 1101",
        "INSTANCE_BLOCK 1110",
        "INSTANCE_BLOCK 1111",
    ];
    for (bits, name) in ALTS.iter().enumerate() {
        let has = |k: usize| bits >> (3 - k) & 1 == 1;
        let mut inst = String::from("instance i { domain = d; ");
        if has(0) {
            inst.push_str("non-fluents = nf; ");
        }
        if has(1) || !has(0) {
            // Without a non-fluents block the objects must come from somewhere.
            inst.push_str("objects { obj : {o1, o2}; }; ");
        }
        if has(2) {
            inst.push_str("init-state { s(o1); }; ");
        }
        if has(3) {
            inst.push_str("max-nondef-actions = 1; ");
        }
        inst.push_str("horizon = 5; discount = 1.0; }");
        // A block's objects and the instance's may not both list the same.
        let nf = match (has(0), has(1)) {
            (true, false) => NF,
            (true, true) => "non-fluents nf { domain = d; non-fluents { K = 2.0; }; }",
            _ => "",
        };
        v.push((name, blocks(&format!("{nf}\n{inst}")), Reads));
    }
    v
}

#[test]
fn every_production_of_rddl_cup_reads_as_rddlsim_reads_it() {
    let mut failures = Vec::new();
    for (name, text, want) in productions() {
        let r = check_texts(&[("p.rddl", &text)], &CheckOptions::default());
        let errors: Vec<_> = r.diags.items.iter().filter(|d| d.is_error()).collect();
        match want {
            Reads => {
                if !errors.is_empty() {
                    failures.push(format!(
                        "{name}: {}",
                        errors
                            .iter()
                            .map(|d| d.message.clone())
                            .collect::<Vec<_>>()
                            .join("; ")
                    ));
                } else if r.model.instances.is_empty() {
                    failures.push(format!("{name}: no instance"));
                }
            }
            Refused(what) => {
                let named = errors
                    .iter()
                    .any(|d| d.code == Code::Unsupported && d.message.contains(what));
                if !named {
                    failures.push(format!(
                        "{name}: expected E0122 naming `{what}`, got {:?}",
                        errors
                            .iter()
                            .map(|d| (d.code, d.message.clone()))
                            .collect::<Vec<_>>()
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A domain that does not parse is reported once: the non-fluents block
/// and instance that name it do not add "unknown domain" errors.
#[test]
fn no_unknown_domain_after_a_domain_that_did_not_parse() {
    let text = x("x +* K");
    let r = check_texts(&[("p.rddl", &text)], &CheckOptions::default());
    let codes: Vec<Code> = r
        .diags
        .items
        .iter()
        .filter(|d| d.is_error())
        .map(|d| d.code)
        .collect();
    assert_eq!(codes, vec![Code::Syntax], "{:?}", r.diags.items);
}
