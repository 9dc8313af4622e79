//! `cargo xtask docs [--check]`: the generated blocks of README.md and docs/src/**/*.md.
//!
//! A block is the lines between `<!-- begin generated: NAME -->` and
//! `<!-- end generated: NAME -->`, each marker alone on its line (outside fenced code). Its
//! content is exactly the text of generator NAME ([`generators::GENERATORS`]): a Markdown table
//! made from the committed CSV files of `results/`, or the case-file reference `rbsm schema`
//! prints. `docs` rewrites the blocks that differ (atomically, only the files whose text
//! changed); `docs --check` writes nothing and fails on any block that differs, names an unknown
//! generator or is malformed, and on a generator no block uses.

pub mod generators;
mod results_files;
mod table;

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

const BEGIN: &str = "<!-- begin generated: ";
const END: &str = "<!-- end generated: ";
const CLOSE: &str = " -->";

/// One generated block of a file: the lines `begin + 1 .. end` (0-based line indices) are its
/// content, `begin` and `end` the marker lines.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Block {
    /// The generator's name.
    pub name: String,
    /// The begin marker's line (0-based).
    pub begin: usize,
    /// The end marker's line (0-based).
    pub end: usize,
}

enum Marker<'a> {
    Begin(&'a str),
    End(&'a str),
}

/// Reads a marker line; `Ok(None)` for any other line, an error for a line that starts like a
/// marker but is not one.
fn marker(line: &str) -> Result<Option<Marker<'_>>, String> {
    let t = line.trim();
    let (rest, begin) = if let Some(r) = t.strip_prefix(BEGIN) {
        (r, true)
    } else if let Some(r) = t.strip_prefix(END) {
        (r, false)
    } else if t.starts_with("<!-- begin generated") || t.starts_with("<!-- end generated") {
        return Err(format!("malformed marker `{t}`"));
    } else {
        return Ok(None);
    };
    let name = rest
        .strip_suffix(CLOSE)
        .map(str::trim)
        .filter(|n| !n.is_empty() && !n.contains(char::is_whitespace))
        .ok_or_else(|| format!("malformed marker `{t}` (want `{BEGIN}NAME{CLOSE}`)"))?;
    Ok(Some(if begin {
        Marker::Begin(name)
    } else {
        Marker::End(name)
    }))
}

/// The blocks of a text, in order. Errors (with 1-based line numbers): a begin inside a block
/// (nesting), an end without its begin or naming another block, a begin without an end, a name
/// used by two blocks of the same text, a malformed marker. Markers inside fenced code (between
/// fences of three backticks or tildes) are text, not markers.
pub fn parse_blocks(text: &str) -> Result<Vec<Block>, String> {
    let mut blocks: Vec<Block> = Vec::new();
    let mut open: Option<(String, usize)> = None;
    let mut fence: Option<&str> = None;
    for (i, line) in text.lines().enumerate() {
        let t = line.trim_start();
        if let Some(f) = fence {
            if t.starts_with(f) {
                fence = None;
            }
            continue;
        }
        // A fence opens only outside a block: a block's content is the generator's own text.
        if open.is_none()
            && let Some(f) = ["```", "~~~"].into_iter().find(|f| t.starts_with(f))
        {
            fence = Some(f);
            continue;
        }
        let Some(m) = marker(line).map_err(|e| format!("line {}: {e}", i + 1))? else {
            continue;
        };
        match (m, &open) {
            (Marker::Begin(name), None) => {
                if blocks.iter().any(|b| b.name == name) {
                    return Err(format!(
                        "line {}: a second block `{name}` (one per file)",
                        i + 1
                    ));
                }
                open = Some((name.to_owned(), i));
            }
            (Marker::Begin(name), Some((outer, at))) => {
                return Err(format!(
                    "line {}: block `{name}` begins inside block `{outer}` (begun on line {}); blocks do not nest",
                    i + 1,
                    at + 1
                ));
            }
            (Marker::End(name), None) => {
                return Err(format!(
                    "line {}: end of block `{name}` without its begin",
                    i + 1
                ));
            }
            (Marker::End(name), Some((outer, at))) => {
                if name != outer {
                    return Err(format!(
                        "line {}: end of block `{name}` inside block `{outer}` (begun on line {})",
                        i + 1,
                        at + 1
                    ));
                }
                blocks.push(Block {
                    name: name.to_owned(),
                    begin: *at,
                    end: i,
                });
                open = None;
            }
        }
    }
    match open {
        Some((name, at)) => Err(format!("line {}: block `{name}` has no end marker", at + 1)),
        None => Ok(blocks),
    }
}

/// The text with each block's content replaced by `content(name)` (which must end with a
/// newline, or be empty); blocks whose content is `None` are left as they are.
pub fn replace_blocks(
    text: &str,
    blocks: &[Block],
    content: impl Fn(&str) -> Option<String>,
) -> String {
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let mut out = String::with_capacity(text.len());
    let mut next = 0;
    for b in blocks {
        let Some(c) = content(&b.name) else { continue };
        out.extend(lines[next..=b.begin].iter().copied());
        if !lines[b.begin].ends_with('\n') {
            out.push('\n');
        }
        out.push_str(&c);
        next = b.end;
    }
    out.extend(lines[next..].iter().copied());
    out
}

/// The block's content as it stands in `text`.
pub fn block_content(text: &str, block: &Block) -> String {
    text.split_inclusive('\n')
        .skip(block.begin + 1)
        .take(block.end - block.begin - 1)
        .collect()
}

/// `None` if equal, else the first differing line (1-based, counted in the block's content) and
/// the two lines (`<none>` past the end).
pub fn first_difference(found: &str, wanted: &str) -> Option<(usize, String, String)> {
    if found == wanted {
        return None;
    }
    let (f, w): (Vec<&str>, Vec<&str>) = (found.lines().collect(), wanted.lines().collect());
    let n = f.len().max(w.len());
    let at = (0..n).find(|&i| f.get(i) != w.get(i)).unwrap_or(n - 1);
    let show = |l: Option<&&str>| l.map_or("<none>".to_owned(), |l| l.to_string());
    Some((at + 1, show(f.get(at)), show(w.get(at))))
}

/// Writes `text` to `path` through a temporary file in the same folder and a rename.
fn write_atomic(path: &Path, text: &str) -> std::io::Result<()> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("file");
    let tmp = path.with_file_name(format!(".{name}.xtask-docs-{}.tmp", std::process::id()));
    fs::write(&tmp, text)?;
    fs::rename(&tmp, path).inspect_err(|_| {
        let _ = fs::remove_file(&tmp);
    })
}

/// README.md and every `.md` file below docs/src/, sorted, relative to `root`.
pub fn doc_files(root: &Path) -> Vec<PathBuf> {
    let mut files = vec![PathBuf::from("README.md")];
    let mut below = Vec::new();
    walk(&root.join("docs/src"), &mut below);
    below.retain(|p| p.extension().is_some_and(|e| e == "md"));
    below.sort();
    files.extend(
        below
            .into_iter()
            .filter_map(|p| p.strip_prefix(root).ok().map(Path::to_path_buf)),
    );
    files
}

/// Every file below `dir` (none if it does not exist).
pub(crate) fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            walk(&p, out);
        } else {
            out.push(p);
        }
    }
}

/// `cargo xtask docs [--check]`.
pub fn run(args: &[String]) -> ExitCode {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives in the workspace")
        .to_path_buf();
    let check = match args {
        [] => false,
        [c] if c == "--check" => true,
        [p, name] if p == "--print" => return print(&root, name),
        _ => {
            eprintln!(
                "error: `docs` takes --check or --print NAME, not `{}`",
                args.join(" ")
            );
            return ExitCode::from(2);
        }
    };
    let report = process(&root, check);
    if report.problems.is_empty() {
        if check {
            eprintln!(
                "docs: {} generated blocks match their generators",
                report.blocks
            );
        } else {
            eprintln!(
                "docs: {} generated blocks, {} files rewritten",
                report.blocks, report.rewritten
            );
        }
        ExitCode::SUCCESS
    } else {
        for p in &report.problems {
            eprintln!("error: {p}");
        }
        eprintln!(
            "docs: {} problem(s){}",
            report.problems.len(),
            if check {
                "; `cargo xtask docs` rewrites the blocks from the committed CSVs"
            } else {
                ""
            }
        );
        ExitCode::FAILURE
    }
}

/// What a run of `docs` found and did.
struct Report {
    problems: Vec<String>,
    blocks: usize,
    rewritten: usize,
}

/// Checks (`check`) or rewrites the blocks of the doc files below `root`.
fn process(root: &Path, check: bool) -> Report {
    let mut problems: Vec<String> = Vec::new();
    // Each generator runs once, when a block first asks for it.
    let mut made: BTreeMap<String, Result<String, String>> = BTreeMap::new();
    let mut used: BTreeSet<String> = BTreeSet::new();
    let mut rewritten = 0;
    let mut n_blocks = 0;
    for file in doc_files(root) {
        let path = root.join(&file);
        let Ok(text) = fs::read_to_string(&path) else {
            if file != Path::new("README.md") || path.exists() {
                problems.push(format!("{}: cannot be read", file.display()));
            }
            continue;
        };
        let blocks = match parse_blocks(&text) {
            Ok(b) => b,
            Err(e) => {
                problems.push(format!("{}: {e}", file.display()));
                continue;
            }
        };
        for b in &blocks {
            n_blocks += 1;
            used.insert(b.name.clone());
            let Some(g) = generators::find(&b.name) else {
                problems.push(format!(
                    "{}:{}: block `{}` names no generator (known: {})",
                    file.display(),
                    b.begin + 1,
                    b.name,
                    generators::names().join(", ")
                ));
                continue;
            };
            let out = made.entry(b.name.clone()).or_insert_with(|| {
                (g.run)(root).map_err(|e| format!("generator `{}`: {e}", g.name))
            });
            match out {
                Err(e) => problems.push(format!("{}:{}: {e}", file.display(), b.begin + 1)),
                Ok(wanted) => {
                    if check
                        && let Some((line, found, want)) =
                            first_difference(&block_content(&text, b), wanted)
                    {
                        problems.push(format!(
                            "{}:{}: block `{}` differs from its generator at its line {line} (file line {}):\n    found:  {found}\n    wanted: {want}",
                            file.display(),
                            b.begin + 1,
                            b.name,
                            b.begin + 1 + line
                        ));
                    }
                }
            }
        }
        if check {
            continue;
        }
        let new = replace_blocks(&text, &blocks, |name| {
            made.get(name).and_then(|r| r.clone().ok())
        });
        if new != text {
            if let Err(e) = write_atomic(&path, &new) {
                problems.push(format!("{}: cannot write: {e}", file.display()));
            } else {
                eprintln!("docs: rewrote {}", file.display());
                rewritten += 1;
            }
        }
    }
    for g in generators::GENERATORS {
        if !used.contains(g.name) {
            let msg = format!("generator `{}` is used by no block ({})", g.name, g.about);
            if check {
                problems.push(msg);
            } else {
                eprintln!("docs: warning: {msg}");
            }
        }
    }
    Report {
        problems,
        blocks: n_blocks,
        rewritten,
    }
}

/// `docs --print NAME`: one generator's text on stdout, the generators listed when unknown.
fn print(root: &Path, name: &str) -> ExitCode {
    let Some(g) = generators::find(name) else {
        eprintln!("error: no generator `{name}`; the generators:");
        for g in generators::GENERATORS {
            eprintln!("  {:<28} {}", g.name, g.about);
        }
        return ExitCode::from(2);
    };
    match (g.run)(root) {
        Ok(text) => {
            print!("{text}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: generator `{name}`: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = "# Title\n\ntext\n<!-- begin generated: a -->\nold\nlines\n<!-- end generated: a -->\nmiddle\n<!-- begin generated: b -->\n<!-- end generated: b -->\nend\n";

    fn content_of(name: &str) -> Option<String> {
        Some(format!("| {name} |\n|---|\n"))
    }

    #[test]
    fn parses_blocks_in_order() {
        let b = parse_blocks(DOC).unwrap();
        assert_eq!(
            b,
            vec![
                Block {
                    name: "a".into(),
                    begin: 3,
                    end: 6
                },
                Block {
                    name: "b".into(),
                    begin: 8,
                    end: 9
                },
            ]
        );
        assert_eq!(block_content(DOC, &b[0]), "old\nlines\n");
        assert_eq!(block_content(DOC, &b[1]), "");
    }

    #[test]
    fn nested_markers_are_an_error() {
        let t = "<!-- begin generated: a -->\n<!-- begin generated: b -->\n<!-- end generated: b -->\n<!-- end generated: a -->\n";
        let e = parse_blocks(t).unwrap_err();
        assert!(e.contains("line 2") && e.contains("nest"), "{e}");
    }

    #[test]
    fn missing_markers_are_an_error() {
        let e = parse_blocks("x\n<!-- begin generated: a -->\ny\n").unwrap_err();
        assert!(e.contains("line 2") && e.contains("no end"), "{e}");
        let e = parse_blocks("x\n<!-- end generated: a -->\n").unwrap_err();
        assert!(e.contains("without its begin"), "{e}");
        let e =
            parse_blocks("<!-- begin generated: a -->\n<!-- end generated: b -->\n").unwrap_err();
        assert!(e.contains("inside block `a`"), "{e}");
        let e = parse_blocks("<!-- begin generated:a-->\n").unwrap_err();
        assert!(e.contains("malformed"), "{e}");
    }

    #[test]
    fn duplicate_blocks_are_an_error() {
        let t = "<!-- begin generated: a -->\n<!-- end generated: a -->\n<!-- begin generated: a -->\n<!-- end generated: a -->\n";
        let e = parse_blocks(t).unwrap_err();
        assert!(e.contains("line 3") && e.contains("second block"), "{e}");
    }

    #[test]
    fn markers_in_fenced_code_are_text() {
        let t = "```md\n<!-- begin generated: a -->\n```\n";
        assert_eq!(parse_blocks(t).unwrap(), vec![]);
    }

    #[test]
    fn replacing_is_idempotent() {
        let once = replace_blocks(DOC, &parse_blocks(DOC).unwrap(), content_of);
        assert_eq!(
            once,
            "# Title\n\ntext\n<!-- begin generated: a -->\n| a |\n|---|\n<!-- end generated: a -->\nmiddle\n<!-- begin generated: b -->\n| b |\n|---|\n<!-- end generated: b -->\nend\n"
        );
        let twice = replace_blocks(&once, &parse_blocks(&once).unwrap(), content_of);
        assert_eq!(once, twice);
        // Every block now matches its generator.
        for b in parse_blocks(&twice).unwrap() {
            assert_eq!(
                first_difference(&block_content(&twice, &b), &content_of(&b.name).unwrap()),
                None
            );
        }
    }

    /// A workspace in a temporary folder: `results/table1_uniaxial.csv` copied, a README with
    /// the block `table1` and a chapter with `text`.
    fn scratch(name: &str, chapter: &str) -> PathBuf {
        let here = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
        let root = std::env::temp_dir().join(format!("xtask-docs-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&root);
        fs::create_dir_all(root.join("results")).unwrap();
        fs::create_dir_all(root.join("docs/src/part")).unwrap();
        fs::copy(
            here.join("results/table1_uniaxial.csv"),
            root.join("results/table1_uniaxial.csv"),
        )
        .unwrap();
        fs::write(
            root.join("README.md"),
            "# r\n<!-- begin generated: table1 -->\n<!-- end generated: table1 -->\n",
        )
        .unwrap();
        fs::write(root.join("docs/src/part/chapter.md"), chapter).unwrap();
        root
    }

    #[test]
    fn docs_writes_then_checks_and_catches_a_doctored_block() {
        let root = scratch(
            "doctored",
            "text\n<!-- begin generated: nosuch -->\n<!-- end generated: nosuch -->\n",
        );
        let r = process(&root, false);
        assert_eq!(r.blocks, 2);
        assert_eq!(r.rewritten, 1);
        assert!(
            r.problems
                .iter()
                .any(|p| p.contains("part/chapter.md:2: block `nosuch` names no generator")),
            "{:?}",
            r.problems
        );
        let readme = fs::read_to_string(root.join("README.md")).unwrap();
        assert!(readme.contains("| ν/ν0 | FE-RBSM |"), "{readme}");
        // A second run rewrites nothing; the check finds the block in order.
        assert_eq!(process(&root, false).rewritten, 0);
        let r = process(&root, true);
        assert!(
            !r.problems.iter().any(|p| p.contains("README")),
            "{:?}",
            r.problems
        );
        assert!(
            r.problems
                .iter()
                .any(|p| p.contains("generator `table2` is used by no block"))
        );
        // A number edited by hand: the check names the file, the block and the line, and writes nothing.
        fs::write(
            root.join("README.md"),
            readme.replacen(
                "| ν/ν0 | FE-RBSM | 1.000000",
                "| ν/ν0 | FE-RBSM | 1.000001",
                1,
            ),
        )
        .unwrap();
        let r = process(&root, true);
        let p = r
            .problems
            .iter()
            .find(|p| p.starts_with("README.md:2: block `table1` differs"))
            .unwrap();
        assert!(
            p.contains("at its line 3 (file line 5)")
                && p.contains("found:  | ν/ν0 | FE-RBSM | 1.000001"),
            "{p}"
        );
        assert!(
            fs::read_to_string(root.join("README.md"))
                .unwrap()
                .contains("1.000001")
        );
        fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn a_doctored_block_fails_the_check() {
        let good = replace_blocks(DOC, &parse_blocks(DOC).unwrap(), content_of);
        let bad = good.replace("| a |", "| a, edited |");
        let b = &parse_blocks(&bad).unwrap()[0];
        let d = first_difference(&block_content(&bad, b), &content_of("a").unwrap());
        assert_eq!(d, Some((1, "| a, edited |".into(), "| a |".into())));
        // A line dropped at the end is reported too.
        let short = good.replace("| b |\n|---|\n", "| b |\n");
        let b = &parse_blocks(&short).unwrap()[1];
        let d = first_difference(&block_content(&short, b), &content_of("b").unwrap());
        assert_eq!(d, Some((2, "<none>".into(), "|---|".into())));
    }
}
