//! `bench/robots/c4p.toml` and `c6p.toml` (the bench's growth table and the N-caster FMUs of
//! `cargo xtask test`) are `robots/c3p.toml` with other casters: the same parameters, line for
//! line, so that a change of the C3P's description is made in them too; and they generate.

const C3P: &str = include_str!("../../robots/c3p.toml");

/// The description from its `name =` line up to the casters (what the variants share but the name).
fn parameters_part(text: &str) -> String {
    let from = text.find("\nname = ").expect("a name line");
    let to = text.find("# One entry per caster").expect("the casters comment");
    let part = &text[from..to];
    let name_end = part[1..].find('\n').unwrap() + 1;
    part[name_end..].to_string()
}

#[test]
fn the_bench_robots_have_the_parameters_of_the_c3p() {
    let c3p = modelgen::description::Description::parse(C3P).unwrap();
    for (file, text, n) in [
        ("c4p.toml", include_str!("../../bench/robots/c4p.toml"), 4),
        ("c6p.toml", include_str!("../../bench/robots/c6p.toml"), 6),
    ] {
        assert_eq!(parameters_part(text), parameters_part(C3P), "bench/robots/{file} differs from robots/c3p.toml");
        let d = modelgen::description::Description::parse(text).unwrap_or_else(|e| panic!("bench/robots/{file}: {e}"));
        assert_eq!(d.parameters, c3p.parameters, "bench/robots/{file}");
        assert_eq!(d.casters.len(), n, "bench/robots/{file}");
    }
}

#[test]
fn the_bench_robots_generate() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    for (file, n) in [("c4p.toml", 4), ("c6p.toml", 6)] {
        let r = modelgen::run(&root.join("bench/robots").join(file)).unwrap_or_else(|e| panic!("{e}"));
        assert!(r.generated.source.contains(&format!("pub const N_CASTERS: usize = {n};")), "{file}");
    }
}
