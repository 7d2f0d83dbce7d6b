fn main() {
    let mut sm = relplan::source::SourceMap::new();
    let mut d = relplan::diag::Diagnostics::new();
    for p in std::env::args().skip(1) {
        let id = sm.load(std::path::Path::new(&p)).unwrap();
        let f = relplan::syntax::parse_file(id, &sm.get(id).text.clone(), &mut d);
        let printed = relplan::syntax::printer::print_file(&f);
        let mut sm2 = relplan::source::SourceMap::new();
        let id2 = sm2.add("printed", printed.clone());
        let mut d2 = relplan::diag::Diagnostics::new();
        let f2 = relplan::syntax::parse_file(id2, &printed, &mut d2);
        let a = relplan::syntax::sexpr::file(&f);
        let b = relplan::syntax::sexpr::file(&f2);
        if a != b || !d2.is_empty() { println!("ROUNDTRIP FAIL {p}"); for x in &d2.items { println!("{}", relplan::diag::short(x, &sm2)); } }
        if std::env::var("DUMP").is_ok() { println!("{}\n{}", printed, a); }
        let printed2 = relplan::syntax::printer::print_file(&f2);
        if printed2 != printed { println!("IDEMPOTENCE FAIL {p}"); }
    }
    for x in &d.items { println!("{}", relplan::diag::short(x, &sm)); }
}
