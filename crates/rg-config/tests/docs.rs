//! The docs cannot drift: `config/README.md` documents every key the config structs accept
//! and no key they refuse, every TOML example in the docs parses, and every link between the
//! docs finds its file and its heading.
//!
//! The accepted keys come from the structs themselves: each table is `deny_unknown_fields`, so
//! a probe key written into it makes serde list the keys it expects ("unknown field `…`,
//! expected one of …"), and a probe value of an enum lists its variants.
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use rg_config::scenario::Scenario;
use rg_config::SystemConfig;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn config_dir() -> PathBuf {
    workspace().join("config")
}

/// The backquoted names after `expected` (or none: "there are no fields") in `message`.
fn expected(message: &str) -> Vec<String> {
    let Some(at) = message.find("expected") else {
        assert!(message.contains("there are no fields"), "no list in: {message}");
        return Vec::new();
    };
    let list = message[at..].lines().next().unwrap_or_default();
    list.split('`').skip(1).step_by(2).map(String::from).collect()
}

/// The error of a system config made of `text` (in `config/`).
fn system_error(text: &str) -> String {
    match SystemConfig::parse(text, &config_dir().join("probe.toml")) {
        Ok(_) => panic!("the probe parsed: {text}"),
        Err(e) => e.to_string(),
    }
}

/// The error of a scenario made of `text` (in `config/robots/`).
fn scenario_error(text: &str) -> String {
    match Scenario::parse(text, &config_dir().join("robots/probe.toml")) {
        Ok(_) => panic!("the probe parsed: {text}"),
        Err(e) => e.to_string(),
    }
}

const SCENARIO: &str = "name = \"p\"\nsamples = 2\nalpha = 0.1\n";

/// Every key a config file accepts, dotted from its file's root (`controller.rate_hz`), per
/// file kind: `system` and `scenario`. A tagged table (`path`, `objective`) has `kind` and the
/// keys of each kind.
fn accepted() -> (BTreeSet<String>, BTreeSet<String>) {
    let fig2 = config_dir().join("paper/fig2.toml");
    let sys = format!("scenario = {:?}\n", fig2.display().to_string());
    let mut system = BTreeSet::new();
    for key in expected(&system_error(&format!("{sys}zz_probe = 1\n"))) {
        system.insert(key);
    }
    for table in ["controller", "plant", "harness", "services"] {
        for key in expected(&system_error(&format!("{sys}[{table}]\nzz_probe = 1\n"))) {
            system.insert(format!("{table}.{key}"));
        }
    }
    let mut scenario = BTreeSet::new();
    for key in expected(&scenario_error(&format!("{SCENARIO}zz_probe = 1\n[path]\nkind = \"hold\"\n"))) {
        scenario.insert(key);
    }
    let hold = "[path]\nkind = \"hold\"\n";
    let tables = [
        ("resolver", format!("{hold}[resolver]\nzz_probe = 1\n")),
        ("limits", format!("{hold}[limits]\nzz_probe = 1\n")),
        ("obstacle", format!("{hold}[obstacle]\nzz_probe = 1\n")),
        ("tool", format!("tool = {{ zz_probe = 1 }}\n{hold}")),
        ("joint_limits", format!("{hold}[joint_limits]\nzz_probe = 1\n")),
        ("objectives", format!("{hold}[objectives]\nzz_probe = 1\n")),
        ("obstacles", format!("{hold}[[obstacles]]\nzz_probe = 1\n")),
    ];
    for (table, text) in tables {
        for key in expected(&scenario_error(&format!("{SCENARIO}{text}"))) {
            scenario.insert(format!("{table}.{key}"));
        }
    }
    for (table, body) in [("path", ""), ("objective", "[path]\nkind = \"hold\"\n")] {
        scenario.insert(format!("{table}.kind"));
        let kinds = expected(&scenario_error(&format!("{SCENARIO}{body}[{table}]\nkind = \"zz_probe\"\n")));
        assert!(!kinds.is_empty(), "{table}.kind lists no kinds");
        for kind in kinds {
            let text = format!("{SCENARIO}{body}[{table}]\nkind = {kind:?}\nzz_probe = 1\n");
            for key in expected(&scenario_error(&text)) {
                scenario.insert(format!("{table}.{key}"));
            }
        }
    }
    (system, scenario)
}

/// The values each enumerated key accepts, from serde's "unknown variant" message.
fn variants() -> Vec<(&'static str, Vec<String>)> {
    let fig2 = config_dir().join("paper/fig2.toml");
    let sys = format!("scenario = {:?}\n", fig2.display().to_string());
    let mut out = Vec::new();
    for (key, table, name) in [
        ("controller.mode", "controller", "mode"),
        ("controller.method", "controller", "method"),
        ("controller.start", "controller", "start"),
        ("controller.fault_reset", "controller", "fault_reset"),
        ("plant.model", "plant", "model"),
        ("plant.damping", "plant", "damping"),
    ] {
        out.push((key, expected(&system_error(&format!("{sys}[{table}]\n{name} = \"zz_probe\"\n")))));
    }
    let hold = "[path]\nkind = \"hold\"\n";
    for (key, text) in [
        ("task", format!("task = \"zz_probe\"\n{hold}")),
        ("resolver.basis", format!("{hold}[resolver]\nbasis = \"zz_probe\"\n")),
        ("path.kind", "[path]\nkind = \"zz_probe\"\n".to_string()),
        ("objective.kind", format!("{hold}[objective]\nkind = \"zz_probe\"\n")),
    ] {
        out.push((key, expected(&scenario_error(&format!("{SCENARIO}{text}")))));
    }
    out
}

/// The rows of `config/README.md` under the heading `## {section}`: each row's key (its first
/// cell, backquoted) and the whole row.
fn documented(section: &str) -> Vec<(String, String)> {
    let text = std::fs::read_to_string(config_dir().join("README.md")).expect("config/README.md");
    let start = text.find(&format!("\n## {section}\n")).unwrap_or_else(|| panic!("no section `## {section}`"));
    let body = &text[start + 1..];
    let body = &body[..body[3..].find("\n## ").map_or(body.len(), |e| e + 3)];
    body.lines()
        .filter_map(|l| l.strip_prefix("| `"))
        .map(|l| (l[..l.find('`').expect("a key")].to_string(), l.to_string()))
        .collect()
}

/// `accepted` keys that are leaves: not a table holding other accepted keys.
fn leaves(accepted: &BTreeSet<String>) -> BTreeSet<String> {
    accepted.iter().filter(|k| !accepted.iter().any(|o| o.starts_with(&format!("{k}.")))).cloned().collect()
}

/// Both ways: every key the structs accept is documented, every documented key is accepted
/// (tables may be documented too).
#[test]
fn config_readme_documents_exactly_the_accepted_keys() {
    let (system, scenario) = accepted();
    for (section, accepted) in [("System config keys", system), ("Scenario keys", scenario)] {
        let rows: BTreeSet<String> = documented(section).into_iter().map(|(k, _)| k).collect();
        let missing: Vec<_> = leaves(&accepted).difference(&rows).cloned().collect();
        let stale: Vec<_> = rows.difference(&accepted).cloned().collect();
        assert!(missing.is_empty(), "config/README.md, {section}: accepted but not documented: {missing:?}");
        assert!(stale.is_empty(), "config/README.md, {section}: documented but not accepted: {stale:?}");
    }
}

/// Every value an enumerated key accepts is named, backquoted, in its row.
#[test]
fn config_readme_names_every_value_of_each_enumerated_key() {
    let rows: Vec<(String, String)> =
        documented("System config keys").into_iter().chain(documented("Scenario keys")).collect();
    for (key, values) in variants() {
        assert!(!values.is_empty(), "{key}: no values listed by serde");
        let row = &rows.iter().find(|(k, _)| k == key).unwrap_or_else(|| panic!("{key} not documented")).1;
        for v in values {
            assert!(row.contains(&format!("`{v}`")), "config/README.md: {key}'s row does not name `{v}`: {row}");
        }
    }
}

/// The Markdown files whose TOML examples are checked.
fn docs() -> Vec<PathBuf> {
    let ws = workspace();
    let mut files = vec![
        ws.join("README.md"),
        ws.join("config/README.md"),
        ws.join("benches/README.md"),
        ws.join("tests/README.md"),
    ];
    for crate_dir in std::fs::read_dir(ws.join("crates")).expect("crates/").flatten() {
        files.push(crate_dir.path().join("README.md"));
    }
    files.retain(|f| f.is_file());
    files
}

/// The ```toml blocks of `text`.
fn toml_blocks(text: &str) -> Vec<String> {
    let mut blocks = Vec::new();
    let mut current: Option<String> = None;
    for line in text.lines() {
        match (&mut current, line.trim_start()) {
            (None, "```toml") => current = Some(String::new()),
            (Some(block), "```") => {
                blocks.push(std::mem::take(block));
                current = None;
            }
            (Some(block), _) => {
                block.push_str(line.trim_start());
                block.push('\n');
            }
            (None, _) => {}
        }
    }
    blocks
}

/// Every TOML example in the docs parses and passes the checks, as what it is: a system config
/// (it names `scenario` or `[robot]`), a scenario (it has `samples`, in `config/robots/`), or a
/// system config's tables (parsed after `scenario = "paper/fig2.toml"`).
#[test]
fn every_toml_example_in_the_docs_parses() {
    let mut checked = 0;
    for file in docs() {
        let text = std::fs::read_to_string(&file).expect("doc");
        for (i, block) in toml_blocks(&text).iter().enumerate() {
            let has = |prefix: &str| block.lines().any(|l| l.starts_with(prefix));
            let result = if has("scenario") || has("[robot]") {
                SystemConfig::parse(block, &config_dir().join("example.toml")).map(|_| ())
            } else if has("samples") {
                Scenario::parse(block, &config_dir().join("robots/example.toml")).map(|_| ())
            } else {
                let text = format!("scenario = \"paper/fig2.toml\"\n{block}");
                SystemConfig::parse(&text, &config_dir().join("example.toml")).map(|_| ())
            };
            if let Err(e) = result {
                panic!("{}: TOML example {} does not parse: {e}\n{block}", file.display(), i + 1);
            }
            checked += 1;
        }
    }
    assert!(checked >= 3, "only {checked} TOML examples found");
}

/// GitHub's anchor of a heading: lower case, punctuation dropped, spaces as `-`.
fn anchor(heading: &str) -> String {
    let text = heading.trim_start_matches('#').trim().to_lowercase();
    text.chars()
        .filter(|c| c.is_alphanumeric() || *c == '-' || *c == ' ' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// Every relative link in the docs (`[text](path#anchor)`) names a file that exists and, with
/// an anchor into a Markdown file, one of its headings.
#[test]
fn every_link_between_the_docs_resolves() {
    let mut checked = 0;
    for file in docs() {
        let text = std::fs::read_to_string(&file).expect("doc");
        let dir = file.parent().expect("dir");
        let mut in_code = false;
        for line in text.lines() {
            if line.trim_start().starts_with("```") {
                in_code = !in_code;
            }
            if in_code {
                continue;
            }
            for (i, _) in line.match_indices("](") {
                let rest = &line[i + 2..];
                let Some(end) = rest.find(')') else { continue };
                let link = &rest[..end];
                if link.starts_with("http") || link.contains(' ') {
                    continue;
                }
                let (path, fragment) = link.split_once('#').unwrap_or((link, ""));
                let target = if path.is_empty() { file.clone() } else { dir.join(path) };
                assert!(target.exists(), "{}: the link {link:?} names no file", file.display());
                if !fragment.is_empty() {
                    let doc = std::fs::read_to_string(&target).expect("linked doc");
                    let found = doc.lines().filter(|l| l.starts_with('#')).any(|h| anchor(h) == fragment);
                    assert!(found, "{}: the link {link:?} names no heading of {}", file.display(), target.display());
                }
                checked += 1;
            }
        }
    }
    assert!(checked >= 20, "only {checked} links found");
}

/// Every TOML file in `config/` says its units, in a comment line beginning `# Units:`.
#[test]
fn every_config_file_states_its_units() {
    let mut files = Vec::new();
    for dir in ["", "paper", "robots"] {
        for entry in std::fs::read_dir(config_dir().join(dir)).expect("config dir").flatten() {
            if entry.path().extension().is_some_and(|e| e == "toml") {
                files.push(entry.path());
            }
        }
    }
    assert!(files.len() >= 20, "{} config files", files.len());
    for f in files {
        let text = std::fs::read_to_string(&f).expect("config file");
        assert!(text.lines().any(|l| l.starts_with("# Units:")), "{}: no `# Units:` comment", f.display());
    }
}
