//! `run`'s and `sweep`'s options are read once, by the library, into the request: every option
//! the table declares reaches [`RunRequest::from_options`], [`engine_spec`],
//! [`CurriculumRequest::from_options`] or [`SweepRequest::from_options`] (a bad value of it is
//! refused naming it), an option not given takes the table's default, and a value of the wrong
//! shape is refused.

use crate::bench::{BenchRequest, BENCH};
use crate::check::CheckRequest;
use crate::options::{Arg, Field, FieldKind, Given, Takes, CHECK, RENDER, RUN, SWEEP};
use crate::pictures::RenderRequest;
use crate::run::{engine_spec, CurriculumRequest, RunRequest};
use crate::sweep::Request as SweepRequest;
use crate::{Animation, DEFAULT_IMAGE_SIZE};
use amnav_engine::error::{Error, Result};
use amnav_engine::model::family::Family;
use amnav_engine::model::world::embedded;

/// `given` read as `run` reads it: a curriculum's request with ⟨train_worlds⟩, a run's
/// otherwise, and the engine's.
fn read(given: &Given) -> Result<()> {
    engine_spec(given)?;
    if given.text("train_worlds").is_some() {
        let family = || {
            Family::parse(
                include_str!("../../worlds/families/forest.toml"),
                "forest.toml",
            )
        };
        CurriculumRequest::from_options(given, family)?;
    } else {
        RunRequest::from_options(vec![embedded("sparse6").unwrap()], None, given)?;
    }
    Ok(())
}

/// `run`'s options with `name` set to `value` and 2 seeds beside it.
fn with(name: &str, value: Arg) -> Given {
    let mut given = Given::new(&RUN);
    if name != "seeds" && name != "seed" {
        given.set("seeds", Arg::One("2".into())).unwrap();
    }
    given.set(name, value).unwrap();
    given
}

/// The option an error names.
fn named(e: Error) -> String {
    match e {
        Error::Option { name, .. } => name,
        other => panic!("not an option's error: {other}"),
    }
}

/// The options of `fields` that take a number or a name, each given `x` (with the option it
/// needs beside it on, and `base`'s): the option each error names, by what `read` made of it.
fn refusals(
    fields: &'static [Field],
    base: &[(&str, Arg)],
    read: impl Fn(&Given) -> Result<()>,
) -> Vec<(&'static str, String)> {
    let mut named_by = Vec::new();
    for field in fields {
        if matches!(field.takes, Takes::Text) || field.kind == FieldKind::Flag {
            continue;
        }
        let mut given = Given::new(fields);
        for (name, value) in base {
            given.set(name, value.clone()).unwrap();
        }
        given.set(field.name, Arg::One("x".into())).unwrap();
        // The options read only beside another: their value is read with it on.
        match field.requires {
            Some("pictures") => given.set("render", Arg::Flag(true)).unwrap(),
            Some(other) => given.set(other, Arg::Flag(true)).unwrap(),
            None => {}
        }
        let refused = read(&given).map_or_else(named, |()| "nothing".into());
        named_by.push((field.name, refused));
    }
    named_by
}

/// A command's reading of its options, as a check: whether it took them.
type Reader = fn(&Given) -> Result<()>;

/// A command: its options, those given beside the one tried, its reader, and the options
/// that take a number or a name.
type Command = (
    &'static [Field],
    &'static [(&'static str, &'static str)],
    Reader,
    &'static [&'static str],
);

#[test]
fn every_option_that_takes_a_number_or_a_name_is_read() {
    let commands: [Command; 5] = [
        (
            &RUN,
            &[],
            read,
            &[
                "seeds",
                "seed",
                "trials",
                "trace",
                "robots",
                "arrived",
                "preset",
                "backend",
                "gpu_api",
                "threads",
                "image_size",
                "frame_size",
                "fps",
                "swarm",
            ],
        ),
        (
            &SWEEP,
            &[("world", "sparse6")],
            |g| SweepRequest::from_options(g).map(|_| ()),
            &[
                "seeds",
                "trials",
                "robots",
                "backend",
                "gpu_api",
                "chunk",
                "threads",
                "image_size",
            ],
        ),
        (
            &CHECK,
            &[],
            |g| CheckRequest::from_options(None, g).map(|_| ()),
            &["seeds", "preset", "trials", "gpu_api", "robots", "arrived"],
        ),
        (
            &BENCH,
            &[],
            |g| BenchRequest::from_options(g).map(|_| ()),
            &[
                "backend",
                "gpu_api",
                "rows",
                "instances",
                "max_decisions",
                "robots",
                "threads",
            ],
        ),
        (
            &RENDER,
            &[("dir", "out/run")],
            |g| RenderRequest::from_options(g).map(|_| ()),
            &["image_size", "frame_size", "fps", "swarm"],
        ),
    ];
    for (fields, base, reader, expected) in commands {
        let base: Vec<(&str, Arg)> = base
            .iter()
            .map(|(n, v)| (*n, Arg::One(v.to_string())))
            .collect();
        let named = refusals(fields, &base, reader);
        let mut names: Vec<&str> = named.iter().map(|(name, _)| *name).collect();
        let mut want = expected.to_vec();
        names.sort();
        want.sort();
        assert_eq!(names, want);
        for (name, refused_naming) in named {
            assert_eq!(name, refused_naming);
        }
    }
}

#[test]
fn a_sweep_reads_its_texts_and_flags() {
    let mut given = Given::new(&SWEEP);
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/sweeps/sensitivity.toml");
    given.set("file", Arg::One(file.into())).unwrap();
    for (name, value) in [
        ("seeds", "4"),
        ("robots", "2"),
        ("shard", "1/3"),
        ("chunk", "64"),
        ("out", "elsewhere"),
        ("preset", "paper"),
    ] {
        given.set(name, Arg::One(value.into())).unwrap();
    }
    given
        .set("grid", Arg::One("sensor_range=0.2,0.4".into()))
        .unwrap();
    given.set("set", Arg::One("eta=0.5".into())).unwrap();
    given.set("force", Arg::Flag(true)).unwrap();
    given.set("render", Arg::Flag(true)).unwrap();
    let request = SweepRequest::from_options(&given).unwrap();
    let definition = &request.plan.definition;
    assert_eq!(definition.seeds, 4);
    assert_eq!(definition.preset, "paper");
    // The file's retreat axis, the grid's sensor range over the file's, and robots=2 last.
    assert_eq!(request.plan.cells.len(), 4 * 2);
    let keys: Vec<&str> = request.plan.axes.iter().map(|a| a.key.as_str()).collect();
    assert_eq!(keys, ["retreat_distance", "sensor_range", "robots"]);
    let shard = request.options.shard.unwrap();
    assert_eq!((shard.index, shard.count), (1, 3));
    assert_eq!(request.options.chunk, Some(64));
    assert_eq!(request.options.out, std::path::PathBuf::from("elsewhere"));
    assert!(request.options.force && request.options.then_render);
    assert_eq!(request.pictures, Some(DEFAULT_IMAGE_SIZE));
    // Nothing but a world: out/sweep, no pictures, the CPU's chunk.
    let mut plain = Given::new(&SWEEP);
    plain.set("world", Arg::One("sparse6".into())).unwrap();
    let request = SweepRequest::from_options(&plain).unwrap();
    assert_eq!(request.options.out, std::path::PathBuf::from("out/sweep"));
    assert_eq!((request.pictures, request.options.chunk), (None, None));
}

#[test]
fn the_defaults_are_the_tables() {
    let given = with("render", Arg::Flag(true));
    let run = RunRequest::from_options(vec![embedded("sparse6").unwrap()], None, &given).unwrap();
    assert_eq!(run.pictures, Some(DEFAULT_IMAGE_SIZE));
    assert_eq!(run.trace, 0);
    assert_eq!(run.animation, None);
    assert_eq!(run.seeds, vec![0, 1]);
    assert_eq!(run.preset.name(), "default");
    let animated = with("animate", Arg::Flag(true));
    let run =
        RunRequest::from_options(vec![embedded("sparse6").unwrap()], None, &animated).unwrap();
    assert_eq!(run.animation, Some(Animation::default()));
    // Nothing given: 1,000 seeds, and no pictures.
    let run = RunRequest::from_options(vec![embedded("sparse6").unwrap()], None, &Given::new(&RUN))
        .unwrap();
    assert_eq!(run.seeds.len(), 1000);
    assert_eq!(run.pictures, None);
    let engine = engine_spec(&Given::new(&RUN)).unwrap();
    assert_eq!(
        (
            engine.backend.to_string(),
            engine.api.to_string(),
            engine.threads
        ),
        ("auto".into(), "auto".into(), None)
    );
}

#[test]
fn seeds_come_as_a_count_a_list_or_one_seed() {
    let request = |given: &Given| {
        RunRequest::from_options(vec![embedded("sparse6").unwrap()], None, given).unwrap()
    };
    assert_eq!(
        request(&with("seeds", Arg::One("3".into()))).seeds,
        [0, 1, 2]
    );
    let listed = with("seeds", Arg::Many(vec!["7".into(), "5".into()]));
    assert_eq!(request(&listed).seeds, [7, 5]);
    assert_eq!(request(&with("seed", Arg::One("9".into()))).seeds, [9]);
    let mut both = with("seed", Arg::One("9".into()));
    both.set("seeds", Arg::One("3".into())).unwrap();
    let refused = RunRequest::from_options(vec![embedded("sparse6").unwrap()], None, &both);
    assert_eq!(
        refused.unwrap_err().to_string(),
        "⟨seed⟩: not with ⟨seeds⟩ (⟨seed⟩ runs one seed, ⟨seeds⟩ many)"
    );
}

#[test]
fn the_flags_and_texts_reach_the_request() {
    let sparse6 = || vec![embedded("sparse6").unwrap()];
    let shared = with("shared_memory", Arg::Flag(true));
    let run = RunRequest::from_options(sparse6(), None, &shared).unwrap();
    assert!(run.robots.shared_memory);
    let set = with("set", Arg::Many(vec!["eta=0.5".into()]));
    let run = RunRequest::from_options(sparse6(), None, &set).unwrap();
    assert_eq!(run.params.differences(), ["eta=0.5"]);
    // A curriculum reads its ranges and ⟨frozen⟩, and refuses the run's options it lacks.
    let mut curriculum = with("train_worlds", Arg::One("0..2".into()));
    curriculum.set("worlds", Arg::One("5..6".into())).unwrap();
    curriculum.set("frozen", Arg::Flag(true)).unwrap();
    let family = || {
        Family::parse(
            include_str!("../../worlds/families/forest.toml"),
            "forest.toml",
        )
    };
    let request = CurriculumRequest::from_options(&curriculum, family).unwrap();
    assert_eq!(
        (request.train, request.eval, request.frozen),
        (0..2, 5..6, true)
    );
    curriculum.set("render", Arg::Flag(true)).unwrap();
    let refused = CurriculumRequest::from_options(&curriculum, family).unwrap_err();
    assert_eq!(named(refused), "render");
}

#[test]
fn a_value_of_the_wrong_shape_is_refused() {
    let mut given = Given::new(&RUN);
    let refused = |r: Result<()>| r.unwrap_err().to_string();
    assert_eq!(
        refused(given.set("render", Arg::One("yes".into()))),
        "⟨render⟩: is on or off, and takes no value"
    );
    assert_eq!(
        refused(given.set("trials", Arg::Many(vec!["1".into(), "2".into()]))),
        "⟨trials⟩: takes one value"
    );
    assert_eq!(
        refused(given.set("bogus", Arg::Flag(true))),
        "⟨bogus⟩: is not an option of this command"
    );
    // A repeated option takes one value as a list of one.
    given.set("set", Arg::One("eta=0.5".into())).unwrap();
    assert_eq!(given.many("set"), ["eta=0.5"]);
}

/// The command line's spelling of a mark (`cli::flag`).
fn flag(name: &str, value: Option<&str>) -> String {
    let flag = format!("--{}", name.replace('_', "-"));
    value.map_or(flag.clone(), |v| format!("{flag} {v}"))
}

/// Python's spelling of a mark (`errors::keyword`).
fn keyword(name: &str, value: Option<&str>) -> String {
    value.map_or(format!("{name}="), |v| format!("{name}='{v}'"))
}

#[test]
fn docs_options_md_is_the_table() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/options.md");
    let generated = crate::options::reference(&flag, &keyword);
    if std::env::var("AMNAV_BLESS").as_deref() == Ok("1") {
        std::fs::write(path, &generated).unwrap();
    }
    let committed =
        std::fs::read_to_string(path).expect("docs/options.md (AMNAV_BLESS=1 writes it)");
    assert!(
        committed == generated,
        "docs/options.md is not the options table: AMNAV_BLESS=1 cargo test --release -p amnav --lib options rewrites it"
    );
    // Every option of run and sweep is on it under both names; every option under its flag.
    for field in RUN.iter().chain(&SWEEP) {
        assert!(
            committed.contains(&format!("`{}`", keyword(field.name, None))),
            "{}",
            field.name
        );
    }
    for field in RENDER.iter().chain(&CHECK) {
        let shown = match field.kind {
            FieldKind::Positional => field.name.to_uppercase(),
            _ => format!("`{}`", flag(field.name, None)),
        };
        assert!(committed.contains(&shown), "{}", field.name);
    }
}

#[test]
fn a_backend_is_chosen_by_one_rule() {
    use amnav_engine::backend::{BackendChoice, Chosen, EngineSpec};
    // A fake GPU: its name, and whether it is a software one.
    type Fake = (&'static str, bool);
    let software = |g: &Fake| g.1.then(|| g.0.to_string());
    let choose = |backend, found: Result<Option<Fake>>| {
        let spec = EngineSpec {
            backend,
            ..EngineSpec::default()
        };
        spec.choose(|_| found, software)
    };
    let said = |c: Result<Chosen<Fake>>| match c {
        Ok(Chosen::Gpu(g)) => format!("gpu {}", g.0),
        Ok(Chosen::Cpu(why)) => format!("cpu {}", why.unwrap_or_default()),
        Err(e) => format!("error {e}"),
    };
    let failed = || Err(Error::Gpu("no device".into()));
    use BackendChoice::{Auto, Cpu, Gpu};
    assert_eq!(said(choose(Cpu, Ok(Some(("card", false))))), "cpu ");
    assert_eq!(
        said(choose(Gpu, Ok(Some(("lavapipe", true))))),
        "gpu lavapipe"
    );
    assert!(said(choose(Gpu, Ok(None))).starts_with("error ⟨backend gpu⟩: no GPU adapter"));
    // The GPU's own error, not a missing adapter's.
    assert!(said(choose(Gpu, failed())).contains("no device"));
    assert_eq!(said(choose(Auto, Ok(Some(("card", false))))), "gpu card");
    assert!(said(choose(Auto, Ok(Some(("lavapipe", true)))))
        .starts_with("cpu only a software GPU adapter (lavapipe) found"));
    assert_eq!(
        said(choose(Auto, Ok(None))),
        "cpu no GPU adapter found; using the CPU path"
    );
    assert!(said(choose(Auto, failed())).starts_with("cpu the GPU could not be used ("));
}
