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

/// `robots/c3p-slip.toml` (the slip model, c3p-model.md §11) is the C3P with the friction
/// contact: its parameters are the C3P's and `mu`, `v_c`, its casters the C3P's.
#[test]
fn the_slip_robot_is_the_c3p_with_friction() {
    use modelgen::description::{Contact, Description};
    let c3p = Description::parse(C3P).unwrap();
    let slip = Description::parse(include_str!("../../robots/c3p-slip.toml")).unwrap();
    assert_eq!(slip.contact, Contact::Friction);
    assert_eq!(slip.casters, c3p.casters);
    assert_eq!(slip.parameters.runtime, c3p.parameters.runtime);
    let (shared, extra) = slip.parameters.physical.split_at(c3p.parameters.physical.len());
    assert_eq!(shared, &c3p.parameters.physical[..], "robots/c3p-slip.toml: the C3P's physical parameters first");
    let names: Vec<&str> = extra.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["mu", "v_c"]);
}

/// The friction contact generates for other caster counts too (the slip model of a 4-caster
/// platform), and its module says so.
#[test]
fn a_four_caster_slip_model_generates() {
    let text = include_str!("../../bench/robots/c4p.toml").replace(
        "\n[parameters.runtime]",
        "\nmu = { value = 0.8, unit = \"1\", range = [0.0, 1.0e2], description = \"friction\" }\n\
         v_c = { value = 1.0e-3, unit = \"m/s\", range = [1.0e-9, 1.0e2], description = \"regularisation\" }\n\
         \n[parameters.runtime]",
    );
    let text = text.replacen("\n[parameters", "\n[contact]\nmodel = \"friction\"\n\n[parameters", 1);
    let d = modelgen::description::Description::parse(&text).unwrap();
    let g = modelgen::codegen::generate(&d, text.as_bytes(), "c4p-slip.toml").unwrap();
    assert_eq!(g.file, "c3p_slip.rs");
    assert!(g.source.contains("pub mod unconstrained"));
    assert!(g.source.contains("pub const N_CASTERS: usize = 4;"));
    assert!(g.source.contains("pub slip_long: [f64; N_CASTERS]"));
}
