//! Guards the architecture:
//! - the layers are crates, and Cargo keeps them: the kernel depends on nothing heavier than
//!   bytemuck (and serde's derives, behind its `serde` feature, for the grid specs that
//!   summary.json holds), only the command line depends on clap, and the Python package on the library
//!   alone (read from `Cargo.lock`, as `cargo tree` shows it);
//! - within each crate, the modules import one another without a cycle (a module may use its
//!   own submodules and those below it, never one that uses it back);
//! - no function of the GPU driver is longer than a screen, and no library function longer than
//!   80 lines;
//! - no library crate spells a command-line flag in what it says: an option is named by its
//!   mark (`⟨seeds⟩`), which each front end words;
//! - code names the crate whose module it uses (`amnav_kernel::layout`), never another crate's
//!   module through its own crate's name (`crate::layout`).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The repository's top level.
fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The source folders of the library crates: this one, the engine and the kernel.
const CRATES: [&str; 5] = [
    "src",
    "crates/engine/src",
    "crates/kernel/src",
    "crates/render/src",
    "crates/paper/src",
];

/// The top-level module a file of `src/` belongs to (`lib` for lib.rs and main.rs).
fn module_of(src: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(src).unwrap();
    let first = rel
        .components()
        .next()
        .unwrap()
        .as_os_str()
        .to_string_lossy();
    first.trim_end_matches(".rs").to_string()
}

/// Each top-level module of a crate and the top-level modules its code names as `crate::X`.
fn import_graph(src: &str) -> BTreeMap<String, BTreeSet<String>> {
    let src = root().join(src);
    let mut files = Vec::new();
    sources(&src, &mut files);
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for file in files {
        let from = module_of(&src, &file);
        if from == "lib" || from == "main" || from == "tests" {
            continue;
        }
        let text = std::fs::read_to_string(&file).unwrap();
        let uses = graph.entry(from.clone()).or_default();
        for (i, _) in text.match_indices("crate::") {
            let name: String = text[i + 7..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            // `crate::Error` and `crate::Result` are the error module's.
            let name = match name.as_str() {
                "Error" | "Result" => "error".to_string(),
                _ => name,
            };
            if !name.is_empty() && name != from && name != "tests" {
                uses.insert(name);
            }
        }
    }
    graph
}

#[test]
fn the_modules_import_one_another_without_a_cycle() {
    for (src, modules) in [
        ("src", ["sweep", "run"]),
        ("crates/render/src", ["animate", "figures"]),
        ("crates/paper/src", ["learning", "unknown"]),
        ("crates/engine/src", ["batch", "gpu"]),
        ("crates/kernel/src", ["cpu", "layout"]),
    ] {
        let graph = import_graph(src);
        assert!(
            modules.iter().all(|m| graph.contains_key(*m)),
            "{src}: {graph:?}"
        );
        no_cycle(&graph);
    }
}

fn no_cycle(graph: &BTreeMap<String, BTreeSet<String>>) {
    // Depth-first search for a back edge, reporting the cycle it closes.
    fn visit(
        node: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) {
        if done.contains(node) {
            return;
        }
        if let Some(k) = path.iter().position(|p| p == node) {
            panic!("import cycle: {} -> {node}", path[k..].join(" -> "));
        }
        path.push(node.to_string());
        for next in graph.get(node).into_iter().flatten() {
            visit(next, graph, path, done);
        }
        path.pop();
        done.insert(node.to_string());
    }
    let mut done = BTreeSet::new();
    for node in graph.keys() {
        visit(node, graph, &mut Vec::new(), &mut done);
    }
}

/// Every function of a source file outside its `#[cfg(test)]` module: its first line (from 1),
/// its length in lines, its name and its first line's text.
fn functions(text: &str) -> Vec<(usize, usize, String, String)> {
    let lines: Vec<&str> = text.lines().collect();
    // The unit tests at the end of a file are not library code.
    let end = lines
        .iter()
        .position(|l| *l == "#[cfg(test)]")
        .unwrap_or(lines.len());
    let mut found = Vec::new();
    for (start, line) in lines[..end].iter().enumerate() {
        let t = line.trim_start();
        let head = ["pub(super) ", "pub(crate) ", "pub ", "const ", "unsafe "]
            .iter()
            .fold(t, |t, p| t.strip_prefix(p).unwrap_or(t));
        let Some(rest) = head.strip_prefix("fn ") else {
            continue;
        };
        if t.ends_with(';') {
            continue;
        }
        let indent = line.len() - t.len();
        // The function ends at the first closing brace at its own indentation.
        let close = lines[start..]
            .iter()
            .position(|l| {
                l.len() > indent && l[..indent].trim().is_empty() && l[indent..].starts_with('}')
            })
            .map_or(lines.len(), |k| start + k);
        let name: String = rest
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        found.push((start + 1, close - start + 1, name, t.to_string()));
    }
    found
}

/// The most lines a function of the GPU driver may span: about a screen.
const SCREEN: usize = 60;

#[test]
fn no_function_of_the_gpu_driver_is_longer_than_a_screen() {
    let mut files = Vec::new();
    sources(&root().join("crates/engine/src/gpu"), &mut files);
    assert!(files.len() > 5, "{files:?}");
    for file in files {
        let text = std::fs::read_to_string(&file).unwrap();
        for (line, length, _, t) in functions(&text) {
            assert!(
                length <= SCREEN,
                "{}:{line}: a function of {length} lines, more than a screen ({SCREEN}): {t}",
                file.display(),
            );
        }
    }
}

/// The most lines any library function may span.
const LONGEST: usize = 80;

#[test]
fn no_library_function_is_longer_than_80_lines() {
    let mut files = Vec::new();
    for src in CRATES.iter().chain(&["crates/cli/src", "python/src"]) {
        sources(&root().join(src), &mut files);
    }
    let tests = root().join("src/tests");
    let mut long = BTreeSet::new();
    let mut seen = 0;
    for file in files.iter().filter(|f| !f.starts_with(&tests)) {
        let text = std::fs::read_to_string(file).unwrap();
        let rel = file
            .strip_prefix(root())
            .unwrap()
            .to_string_lossy()
            .to_string();
        for (line, length, name, _) in functions(&text) {
            seen += 1;
            if length > LONGEST {
                long.insert((rel.clone(), name, line, length));
            }
        }
    }
    assert!(seen > 700, "only {seen} functions found");
    let long: Vec<String> = long
        .iter()
        .map(|(f, n, line, length)| format!("{f}:{line}: {n}, {length} lines"))
        .collect();
    assert!(
        long.is_empty(),
        "functions longer than {LONGEST} lines (split them into the work they do and the text they write):\n{}",
        long.join("\n")
    );
}

/// The string literals of one line of Rust (a char literal such as `'"'` is not one).
fn literals(line: &str) -> Vec<String> {
    let chars: Vec<char> = line.chars().collect();
    let (mut out, mut i, mut current) = (Vec::new(), 0, None::<String>);
    while i < chars.len() {
        let c = chars[i];
        match current.as_mut() {
            None if c == '/' && chars.get(i + 1) == Some(&'/') => break,
            None if c == '\'' && chars.get(i + 2) == Some(&'\'') => i += 2,
            None if c == '\''
                && chars.get(i + 1) == Some(&'\\')
                && chars.get(i + 3) == Some(&'\'') =>
            {
                i += 3
            }
            None if c == '"' => current = Some(String::new()),
            None => {}
            Some(text) if c == '\\' => {
                text.push(c);
                if let Some(&next) = chars.get(i + 1) {
                    text.push(next);
                }
                i += 1;
            }
            Some(_) if c == '"' => out.push(current.take().unwrap()),
            Some(text) => text.push(c),
        }
        i += 1;
    }
    out
}

/// The lines of `text` whose string literals spell a command-line flag (`--seeds`), but for
/// those that say they are a shell command.
fn flag_spellings(text: &str) -> Vec<(usize, String)> {
    let is_flag = |s: &str| {
        s.match_indices("--")
            .any(|(i, _)| s[i + 2..].starts_with(|c: char| c.is_ascii_lowercase() || c == '{'))
    };
    text.lines()
        .enumerate()
        .filter(|(_, line)| !line.contains("a shell command, not a message"))
        .filter(|(_, line)| literals(line).iter().any(|l| is_flag(l)))
        .map(|(i, line)| (i + 1, line.trim().to_string()))
        .collect()
}

#[test]
fn the_scan_for_flag_spellings_finds_them() {
    let text = "let a = \"give --seeds\";\nlet b = format!(\"--{}\", n);\n// \"--out\" in a comment\nlet c = '\"'; let d = \"a---|b\";\nlet e = \"x\" // \"--out\"\n";
    assert_eq!(
        flag_spellings(text)
            .iter()
            .map(|(l, _)| *l)
            .collect::<Vec<_>>(),
        vec![1, 2]
    );
    assert_eq!(literals(r#"f('"', "a \" b", "c")"#), vec!["a \\\" b", "c"]);
}

/// A scan's hits in `file` (line, code), each as `path:line: code` from the repository root.
fn located(file: &Path, hits: Vec<(usize, String)>) -> impl Iterator<Item = String> {
    let rel = file.strip_prefix(root()).unwrap().display().to_string();
    hits.into_iter()
        .map(move |(line, code)| format!("{rel}:{line}: {code}"))
}

#[test]
fn no_library_crate_spells_a_flag() {
    let mut files = Vec::new();
    for src in CRATES {
        sources(&root().join(src), &mut files);
    }
    let tests = root().join("src/tests");
    let mut found = Vec::new();
    for file in files.iter().filter(|f| !f.starts_with(&tests)) {
        let text = std::fs::read_to_string(file).unwrap();
        // A file's unit tests may say what a front end prints.
        let text = text.split("#[cfg(test)]").next().unwrap_or("");
        found.extend(located(file, flag_spellings(text)));
    }
    assert!(
        found.is_empty(),
        "the library names an option by its mark (`⟨seeds⟩`, `⟨backend gpu⟩`), and each front end words it; these spell a flag:\n{}",
        found.join("\n")
    );
}

/// The top-level modules of a crate's source folder: its files but `lib.rs`, and its folders
/// that hold a `mod.rs`.
fn modules_of(src: &Path) -> BTreeSet<String> {
    let mut modules = BTreeSet::new();
    for entry in std::fs::read_dir(src).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let is_module = if path.is_dir() {
            path.join("mod.rs").exists()
        } else {
            path.extension().is_some_and(|e| e == "rs") && name != "lib"
        };
        if is_module {
            modules.insert(name);
        }
    }
    modules
}

/// The lines of code of `text` (numbered from 1; comments aside) that reach one of
/// `foreign`, another crate's modules, through `crate::`.
fn through_crate(text: &str, foreign: &BTreeSet<String>) -> Vec<(usize, String)> {
    let mut found = Vec::new();
    for (n, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("//") {
            continue;
        }
        let reaches = foreign.iter().any(|m| {
            let path = format!("crate::{m}");
            line.match_indices(&path).any(|(at, _)| {
                let before = line[..at].chars().next_back();
                let after = line[at + path.len()..].chars().next();
                // `$crate::` is a macro's own crate; `crate::layouts` another name.
                before != Some('$')
                    && before.is_none_or(|c| !c.is_alphanumeric() && c != '_')
                    && after.is_none_or(|c| !c.is_alphanumeric() && c != '_')
            })
        });
        if reaches {
            found.push((n + 1, line.trim().to_owned()));
        }
    }
    found
}

#[test]
fn the_scan_for_a_crates_borrowed_modules_finds_them() {
    let foreign: BTreeSet<String> = ["layout".to_owned(), "cpu".to_owned()].into();
    let text = "use crate::layout::State;\nuse crate::layouts::X;\n$crate::cpu::f();\nuse amnav_kernel::cpu::sight;\nlet x = crate::cpu;\n/// [`crate::layout`]";
    let found: Vec<usize> = through_crate(text, &foreign)
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    assert_eq!(found, vec![1, 5]);
}

#[test]
fn code_names_the_crate_whose_module_it_uses() {
    let mut found = Vec::new();
    for src in CRATES {
        let own = modules_of(&root().join(src));
        let foreign: BTreeSet<String> = CRATES
            .iter()
            .filter(|other| *other != &src)
            .flat_map(|other| modules_of(&root().join(other)))
            .filter(|m| !own.contains(m))
            .collect();
        let mut files = Vec::new();
        sources(&root().join(src), &mut files);
        // This file quotes the pattern it looks for.
        let this = root().join(file!());
        for file in files.into_iter().filter(|f| *f != this) {
            let text = std::fs::read_to_string(&file).unwrap();
            found.extend(located(&file, through_crate(&text, &foreign)));
        }
    }
    assert!(
        found.is_empty(),
        "these name another crate's module as their own crate's (name the crate: `amnav_kernel::layout`):\n{}",
        found.join("\n")
    );
}

/// Each package of `Cargo.lock` and the packages it depends on, directly.
fn lock_graph() -> BTreeMap<String, Vec<String>> {
    let text = std::fs::read_to_string(root().join("Cargo.lock")).unwrap();
    let lock: toml::Value = toml::from_str(&text).unwrap();
    let mut graph = BTreeMap::new();
    for package in lock["package"].as_array().unwrap() {
        let deps: Vec<String> = package
            .get("dependencies")
            .and_then(|d| d.as_array())
            .map(|d| {
                d.iter()
                    // "name" or "name version" when two versions are locked.
                    .map(|v| v.as_str().unwrap().split(' ').next().unwrap().to_string())
                    .collect()
            })
            .unwrap_or_default();
        graph
            .entry(package["name"].as_str().unwrap().to_string())
            .or_insert_with(Vec::new)
            .extend(deps);
    }
    graph
}

/// Where each of this repository's packages is.
const PACKAGES: [(&str, &str); 7] = [
    ("amnav", "."),
    ("amnav-kernel", "crates/kernel"),
    ("amnav-engine", "crates/engine"),
    ("amnav-render", "crates/render"),
    ("amnav-paper", "crates/paper"),
    ("amnav-cli", "crates/cli"),
    ("amnav-python", "python"),
];

/// The packages one of ours names under `[dependencies]` in its Cargo.toml: what it is built
/// with, as `cargo tree -e normal` shows it (`Cargo.lock` also holds the dev-dependencies, such
/// as criterion's clap).
fn normal_dependencies(package: &str) -> Vec<String> {
    let dir = PACKAGES.iter().find(|(p, _)| *p == package).unwrap().1;
    let text = std::fs::read_to_string(root().join(dir).join("Cargo.toml")).unwrap();
    let manifest: toml::Value = toml::from_str(&text).unwrap();
    manifest["dependencies"]
        .as_table()
        .unwrap()
        .keys()
        .cloned()
        .collect()
}

/// Every package one of ours is built with, directly or not.
fn depends_on(graph: &BTreeMap<String, Vec<String>>, package: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut next = normal_dependencies(package);
    seen.extend(next.iter().cloned());
    while let Some(p) = next.pop() {
        // One of ours: what its Cargo.toml builds it with; another's: its entry in the lock.
        let deps = if PACKAGES.iter().any(|(ours, _)| *ours == p) {
            normal_dependencies(&p)
        } else {
            graph.get(&p).cloned().unwrap_or_default()
        };
        for d in deps {
            if seen.insert(d.clone()) {
                next.push(d);
            }
        }
    }
    seen
}

#[test]
fn cargo_keeps_the_layers() {
    let graph = lock_graph();
    assert!(
        PACKAGES.iter().all(|(p, _)| graph.contains_key(*p)),
        "{:?}",
        graph.keys()
    );
    let kernel = depends_on(&graph, "amnav-kernel");
    assert!(kernel.contains("bytemuck"), "{kernel:?}");
    for heavy in [
        "wgpu",
        "clap",
        "plotters",
        "pyo3",
        "serde_json",
        "amnav-engine",
    ] {
        assert!(!kernel.contains(heavy), "the kernel depends on {heavy}");
    }
    let engine = depends_on(&graph, "amnav-engine");
    assert!(engine.contains("wgpu") && engine.contains("amnav-kernel"));
    for heavy in ["clap", "plotters", "pyo3", "amnav"] {
        assert!(!engine.contains(heavy), "the engine depends on {heavy}");
    }
    // Only the command line depends on clap.
    let with_clap: Vec<&str> = PACKAGES
        .iter()
        .map(|(p, _)| *p)
        .filter(|p| depends_on(&graph, p).contains("clap"))
        .collect();
    assert_eq!(with_clap, ["amnav-cli"]);
    // Only the pictures draw: the library and the layers below it build without plotters,
    // png and image, and of our crates only the render crate names them.
    for drawing in ["plotters", "png", "image"] {
        for below in ["amnav", "amnav-engine", "amnav-kernel"] {
            assert!(
                !depends_on(&graph, below).contains(drawing),
                "{below} depends on {drawing}"
            );
        }
        let naming: Vec<&str> = PACKAGES
            .iter()
            .map(|(p, _)| *p)
            .filter(|p| normal_dependencies(p).iter().any(|d| d == drawing))
            .collect();
        assert_eq!(naming, ["amnav-render"], "{drawing}");
    }
    // The Python package reaches the engine and the kernel through the library only (and
    // draws its frames through the render crate).
    let python: Vec<String> = normal_dependencies("amnav-python")
        .into_iter()
        .filter(|d| d.starts_with("amnav"))
        .collect();
    assert_eq!(python, ["amnav", "amnav-render"]);
    assert!(normal_dependencies("amnav-cli").contains(&"amnav".to_string()));
}
