//! Expressions: rddlsim's precedence, literals, and the printer's
//! parenthesisation, including a property test over random trees.

use proptest::prelude::*;
use relplan_front::diag::Diagnostics;
use relplan_front::source::FileId;
use relplan_front::syntax::ast::*;
use relplan_front::syntax::{parse_expr, printer, sexpr};

fn tree(src: &str) -> String {
    let mut d = Diagnostics::new();
    let e = parse_expr(FileId(0), src, &mut d).unwrap_or_else(|| panic!("{src}: {:?}", d.items));
    assert!(!d.has_errors(), "{src}: {:?}", d.items);
    sexpr::expr(&e)
}

/// Expected trees written from rddlsim's grammar (rddl.cup precedence:
/// quantifiers and aggregations loosest, then <=>, =>, |, ^, comparisons,
/// + -, * /, and `~` with unary minus tightest, since both productions say
/// `%prec UMINUS`; all left-associative).
#[test]
fn precedence_follows_rddlsim() {
    let cases = [
        (
            "sum_{?x : t} [p(?x)] + 1",
            "(sum ((?x t)) (+ (pvar p (?x)) 1))",
        ),
        (
            "exists_{?x : t} p(?x) ^ q",
            "(exists ((?x t)) (^ (pvar p (?x)) (pvar q)))",
        ),
        (
            "a ^ exists_{?x : t} p(?x) | q",
            "(^ (pvar a) (exists ((?x t)) (| (pvar p (?x)) (pvar q))))",
        ),
        // `NOT EXPR %prec UMINUS`: `~` binds as tightly as unary minus.
        ("~a == b", "(== (not (pvar a)) (pvar b))"),
        ("~a < n", "(< (not (pvar a)) (pvar n))"),
        ("~a * b", "(* (not (pvar a)) (pvar b))"),
        ("~a + b < c", "(< (+ (not (pvar a)) (pvar b)) (pvar c))"),
        ("~(a < n)", "(not (< (pvar a) (pvar n)))"),
        ("-a < ~b", "(< (neg (pvar a)) (not (pvar b)))"),
        (
            "~exists_{?x : t} p(?x) ^ q",
            "(not (exists ((?x t)) (^ (pvar p (?x)) (pvar q))))",
        ),
        ("~a ^ b", "(^ (not (pvar a)) (pvar b))"),
        ("a | b ^ c", "(| (pvar a) (^ (pvar b) (pvar c)))"),
        ("a => b => c", "(=> (=> (pvar a) (pvar b)) (pvar c))"),
        ("a <=> b | c", "(<=> (pvar a) (| (pvar b) (pvar c)))"),
        ("a => b <=> c", "(<=> (=> (pvar a) (pvar b)) (pvar c))"),
        ("a & b", "(^ (pvar a) (pvar b))"),
        ("-a * b", "(* (neg (pvar a)) (pvar b))"),
        ("a - b - c", "(- (- (pvar a) (pvar b)) (pvar c))"),
        ("a / b * c", "(* (/ (pvar a) (pvar b)) (pvar c))"),
        ("a + b * c", "(+ (pvar a) (* (pvar b) (pvar c)))"),
        ("a < b + 1", "(< (pvar a) (+ (pvar b) 1))"),
        (
            "a + b <= c ^ d",
            "(^ (<= (+ (pvar a) (pvar b)) (pvar c)) (pvar d))",
        ),
        ("if (c) then 1 else 2 + 3", "(if (pvar c) 1 (+ 2 3))"),
        ("1 + if (c) then 1 else 2", "(+ 1 (if (pvar c) 1 2))"),
        ("a - -b", "(- (pvar a) (neg (pvar b)))"),
        ("[a + b] * c", "(* (+ (pvar a) (pvar b)) (pvar c))"),
        (
            "max[a, b] + abs[c]",
            "(+ (call max (pvar a) (pvar b)) (call abs (pvar c)))",
        ),
        ("p'(?x, $o, @e)", "(pvar p' (?x $o @e))"),
        (
            "Bernoulli(.45 + .5 * x)",
            "(Bernoulli (+ 0.45 (* 0.5 (pvar x))))",
        ),
        (
            "Discrete(t, @a : 0.25, @b : 1 - 0.25)",
            "(Discrete (type t) (@a 0.25) (@b (- 1 0.25)))",
        ),
        (
            "switch (s) { case @a : 1, default : 2 }",
            "(switch (pvar s) (case @a 1) (default 2))",
        ),
        ("x ~= y", "(~= (pvar x) (pvar y))"),
        ("pos-inf > neg-inf", "(> pos-inf neg-inf)"),
        ("REBOOT-PROB - x", "(- (pvar REBOOT-PROB) (pvar x))"),
    ];
    for (src, want) in cases {
        assert_eq!(tree(src), want, "{src}");
    }
}

#[test]
fn numbers_keep_their_kind() {
    assert_eq!(tree("3"), "3");
    assert_eq!(tree("3.0"), "3.0");
    assert_eq!(tree(".5"), "0.5");
    assert_eq!(tree("1."), "1.0");
    assert_eq!(tree("1e-3"), "0.001");
    assert_eq!(tree("2E2"), "200.0");
}

fn v(name: &str) -> Expr {
    Expr::new(ExprKind::PVar(PVarExpr {
        name: Ident::new(name),
        primed: false,
        args: None,
        span: Default::default(),
    }))
}

fn bin(op: BinOp, a: Expr, b: Expr) -> Expr {
    Expr::new(ExprKind::Binary(op, Box::new(a), Box::new(b)))
}

#[test]
fn printer_adds_the_parentheses_precedence_needs() {
    let sum = Expr::new(ExprKind::Aggregation {
        op: AggOp::Sum,
        vars: vec![TypedVar {
            var: Ident::new("x"),
            ty: Ident::new("t"),
        }],
        body: Box::new(v("p")),
    });
    let cases = [
        (
            bin(BinOp::Mul, bin(BinOp::Add, v("a"), v("b")), v("c")),
            "(a + b) * c",
        ),
        (
            bin(BinOp::Sub, v("a"), bin(BinOp::Sub, v("b"), v("c"))),
            "a - (b - c)",
        ),
        (
            bin(BinOp::Sub, bin(BinOp::Sub, v("a"), v("b")), v("c")),
            "a - b - c",
        ),
        (
            Expr::new(ExprKind::Unary(
                UnOp::Not,
                Box::new(bin(BinOp::And, v("a"), v("b"))),
            )),
            "~(a ^ b)",
        ),
        (
            Expr::new(ExprKind::Unary(
                UnOp::Not,
                Box::new(bin(BinOp::Eq, v("a"), v("b"))),
            )),
            "~(a == b)",
        ),
        (
            bin(
                BinOp::Eq,
                Expr::new(ExprKind::Unary(UnOp::Not, Box::new(v("a")))),
                v("b"),
            ),
            "(~a) == b",
        ),
        (
            bin(BinOp::Add, sum.clone(), Expr::new(ExprKind::Int(1))),
            "(sum_{?x : t} [p]) + 1",
        ),
        (
            bin(BinOp::Add, Expr::new(ExprKind::Int(1)), sum),
            "1 + (sum_{?x : t} [p])",
        ),
    ];
    for (e, want) in cases {
        assert_eq!(printer::expr(&e), want);
    }
}

// ---- property test: random trees print to text that parses back to them.

fn leaf() -> impl Strategy<Value = Expr> {
    prop_oneof![
        any::<bool>().prop_map(|b| Expr::new(ExprKind::Bool(b))),
        (0i64..1000).prop_map(|n| Expr::new(ExprKind::Int(n))),
        (0u32..1000).prop_map(|n| Expr::new(ExprKind::Real(n as f64 / 8.0))),
        "[a-z][a-z0-9_-]{0,5}[a-z]"
            .prop_filter("keywords", |s| ![
                "if",
                "then",
                "else",
                "case",
                "true",
                "false",
                "switch",
                "default",
                "otherwise"
            ]
            .contains(&s.as_str()))
            .prop_map(|s| v(&s)),
        "[a-z]{1,3}".prop_map(|s| Expr::new(ExprKind::Var(s))),
        "[a-z]{1,3}".prop_map(|s| Expr::new(ExprKind::Enum(s))),
        "[a-z]{1,3}".prop_map(|s| Expr::new(ExprKind::Object(s))),
    ]
}

fn binop() -> impl Strategy<Value = BinOp> {
    prop_oneof![
        Just(BinOp::Equiv),
        Just(BinOp::Imply),
        Just(BinOp::Or),
        Just(BinOp::And),
        Just(BinOp::Eq),
        Just(BinOp::Neq),
        Just(BinOp::Lt),
        Just(BinOp::Le),
        Just(BinOp::Gt),
        Just(BinOp::Ge),
        Just(BinOp::Add),
        Just(BinOp::Sub),
        Just(BinOp::Mul),
        Just(BinOp::Div),
    ]
}

fn aggop() -> impl Strategy<Value = AggOp> {
    prop_oneof![
        Just(AggOp::Sum),
        Just(AggOp::Prod),
        Just(AggOp::Min),
        Just(AggOp::Max),
        Just(AggOp::Argmin),
        Just(AggOp::Argmax),
        Just(AggOp::Forall),
        Just(AggOp::Exists),
    ]
}

fn expr_tree() -> impl Strategy<Value = Expr> {
    leaf().prop_recursive(6, 48, 4, |inner| {
        prop_oneof![
            (binop(), inner.clone(), inner.clone()).prop_map(|(op, a, b)| bin(op, a, b)),
            inner
                .clone()
                .prop_map(|a| Expr::new(ExprKind::Unary(UnOp::Not, Box::new(a)))),
            inner
                .clone()
                .prop_map(|a| Expr::new(ExprKind::Unary(UnOp::Neg, Box::new(a)))),
            (aggop(), inner.clone()).prop_map(|(op, b)| Expr::new(ExprKind::Aggregation {
                op,
                vars: vec![TypedVar {
                    var: Ident::new("x"),
                    ty: Ident::new("t")
                }],
                body: Box::new(b),
            })),
            (inner.clone(), inner.clone(), inner.clone()).prop_map(|(c, t, e)| Expr::new(
                ExprKind::If {
                    cond: Box::new(c),
                    then: Box::new(t),
                    otherwise: Box::new(e),
                }
            )),
            prop::collection::vec(inner.clone(), 1..3).prop_map(|args| Expr::new(ExprKind::PVar(
                PVarExpr {
                    name: Ident::new("f"),
                    primed: false,
                    args: Some(args),
                    span: Default::default(),
                }
            ))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Expr::new(ExprKind::Call {
                func: Ident::new("max"),
                args: vec![a, b],
            })),
            inner.clone().prop_map(|a| Expr::new(ExprKind::Dist {
                kind: DistKind::Bernoulli,
                type_arg: None,
                args: vec![a],
                cases: vec![],
            })),
            (inner.clone(), inner.clone()).prop_map(|(s, b)| Expr::new(ExprKind::Switch {
                scrutinee: Box::new(s),
                cases: vec![
                    SwitchCase {
                        pattern: Some(Literal {
                            kind: LitKind::Enum("a".into()),
                            span: Default::default()
                        }),
                        body: b.clone(),
                        span: Default::default(),
                    },
                    SwitchCase {
                        pattern: None,
                        body: b,
                        span: Default::default()
                    }
                ],
            })),
        ]
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]
    #[test]
    fn printed_trees_parse_back_to_themselves(e in expr_tree()) {
        let text = printer::expr(&e);
        let mut d = Diagnostics::new();
        let back = parse_expr(FileId(0), &text, &mut d);
        prop_assert!(!d.has_errors(), "{text}: {:?}", d.items);
        let back = back.unwrap();
        prop_assert_eq!(sexpr::expr(&back), sexpr::expr(&e), "printed as {}", text);
    }
}

#[test]
fn vector_distributions_parse_as_rddlsim_writes_them() {
    // rddl.cup: `Multinomial(type, count, cases)`, `Dirichlet(type, alpha)`.
    for src in [
        "Multinomial(col, 10, @r : 0.2, @g : 0.3 * p, @b : 0.5)",
        "Dirichlet(col, 2.0)",
        "Discrete(col, @r : 0.5, @b : 0.5)",
    ] {
        let mut d = Diagnostics::new();
        let e =
            parse_expr(FileId(0), src, &mut d).unwrap_or_else(|| panic!("{src}: {:?}", d.items));
        assert!(!d.has_errors(), "{src}: {:?}", d.items);
        let ExprKind::Dist { args, cases, .. } = &e.kind else {
            panic!("{src}: not a distribution");
        };
        let expected = match src.split('(').next() {
            Some("Multinomial") => (1, 3),
            Some("Dirichlet") => (1, 0),
            _ => (0, 2),
        };
        assert_eq!((args.len(), cases.len()), expected, "{src}");
        // The printer writes it back in the same form.
        assert_eq!(printer::expr(&e), src);
    }
}

/// The grammar's distribution keywords and the distribution table name the
/// same distributions: a keyword without a row (or a row without a
/// keyword) fails here, not silently at run time.
#[test]
fn the_grammar_and_the_distribution_table_name_the_same_distributions() {
    use relplan_front::syntax::ast::DistKind;
    let grammar = std::fs::read_to_string(crate::common::root().join("grammar/rddl.pest")).unwrap();
    let mut in_grammar = std::collections::BTreeSet::new();
    for rule in ["dist_name", "typed_dist_name"] {
        let start = grammar
            .find(&format!("\n{rule} = "))
            .unwrap_or_else(|| panic!("no rule `{rule}` in the grammar"));
        let body = &grammar[start..];
        let body = &body[..body.find("~ !name_char").unwrap()];
        for name in body.split('"').skip(1).step_by(2) {
            in_grammar.insert(name.to_string());
        }
    }
    let in_table: std::collections::BTreeSet<String> =
        DistKind::ALL.iter().map(|d| d.name().to_string()).collect();
    assert_eq!(in_grammar, in_table);
    for d in DistKind::ALL {
        assert_eq!(DistKind::from_name(d.name()), Some(*d));
        let s = d.spec();
        assert!(s.usage.contains(d.name()), "{}: {}", d.name(), s.usage);
    }
}

relplan_front::choices! {
    /// A choice whose printed names are not its variants' names in any case.
    pub enum Spelled: "spelling" {
        /// One.
        DpUct = "dp-uct",
        /// Two, with an alias.
        RexE3 = "rex" | "rex-e3",
        /// Three.
        Vi = "vi",
    }
}

/// Choices serialize as the command line spells them (the first name), so
/// a `config.json` reads back on the command line.
#[test]
fn choices_serialize_as_their_printed_names() {
    for (c, want) in [
        (Spelled::DpUct, "dp-uct"),
        (Spelled::RexE3, "rex"),
        (Spelled::Vi, "vi"),
    ] {
        let json = serde_json::to_string(&c).unwrap();
        assert_eq!(json, format!("\"{want}\""));
        assert_eq!(want.parse::<Spelled>().unwrap(), c);
    }
}
