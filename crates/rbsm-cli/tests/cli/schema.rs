//! `rbsm schema`: the case file's reference, and the page `docs/src/case-file.md` that holds it.

use std::path::Path;

use crate::{Scratch, rbsm, texts};

const BEGIN: &str = "<!-- begin generated: case-file-reference -->\n";
const END: &str = "<!-- end generated: case-file-reference -->";

fn page() -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/src/case-file.md");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn schema_prints_the_reference_in_text_and_markdown() {
    let (help, _) = texts(&rbsm(&["--help"]));
    assert!(help.contains("schema"), "{help}");
    let o = rbsm(&["schema"]);
    assert!(o.status.success(), "{}", texts(&o).1);
    assert_eq!(texts(&o).0, rbsm_cli::schema::text());
    let o = rbsm(&["schema", "--markdown"]);
    assert!(o.status.success(), "{}", texts(&o).1);
    let (md, _) = texts(&o);
    assert_eq!(md, rbsm_cli::schema::markdown());
    assert!(
        md.ends_with("|\n") && !md.ends_with("\n\n"),
        "one final newline"
    );
    for heading in [
        "### `[material.damage]`",
        "#### `[analysis]` kind = `\"incremental\"`",
        "#### `[ensemble.reference]` kind = `\"kirsch\"`",
        "#### `[kinematics.rbsm]`",
        "| key | type | default | unit | meaning |",
    ] {
        assert!(md.contains(heading), "{heading}");
    }
    // Usage errors are clap's.
    assert_eq!(rbsm(&["schema", "--html"]).status.code(), Some(2));
}

#[test]
fn the_case_file_page_holds_the_current_reference() {
    let page = page();
    let (Some(begin), Some(end)) = (page.find(BEGIN), page.find(END)) else {
        panic!(
            "docs/src/case-file.md lacks the lines `{}` and `{END}`",
            BEGIN.trim_end()
        );
    };
    assert!(
        begin < end,
        "the markers of docs/src/case-file.md are out of order"
    );
    let block = &page[begin + BEGIN.len()..end];
    assert!(
        block == rbsm_cli::schema::markdown(),
        "docs/src/case-file.md's reference differs from `rbsm schema --markdown`: run `cargo xtask docs`"
    );
}

#[test]
fn the_case_file_pages_example_passes_check() {
    let page = page();
    let start = page.find("```toml\n").expect("an example case") + "```toml\n".len();
    let len = page[start..].find("```").expect("the example's end");
    let dir = Scratch::new("case-file-page");
    let case = dir.case("example.toml", &page[start..start + len]);
    let o = rbsm(&["check", &case, "--quiet"]);
    assert!(o.status.success(), "{}", texts(&o).1);
}

#[test]
fn list_names_every_kind_and_the_tessellation_and_analysis_keys() {
    use rbsm_cli::schema::{SCHEMA, Ty};
    let list = rbsm_cli::list_text();
    let has = |word: &str| {
        list.split(|c: char| !(c.is_alphanumeric() || c == '_' || c == '-'))
            .any(|w| w == word)
    };
    let mut missing = Vec::new();
    for e in SCHEMA {
        if let (Ty::Tag, Some(kind)) = (e.ty, e.kind)
            && !has(kind)
        {
            missing.push(format!("{} kind = \"{kind}\"", e.section));
        }
        if matches!(e.section, "[tessellation]" | "[analysis]") && e.ty != Ty::Tag && !has(e.key) {
            missing.push(format!("{} {}", e.section, e.key));
        }
        if let Ty::Choice(choices) = e.ty
            && e.section == "[analysis]"
        {
            for c in choices {
                if !has(c) {
                    missing.push(format!("{} {} = \"{c}\"", e.section, e.key));
                }
            }
        }
    }
    assert!(missing.is_empty(), "`rbsm list` leaves out {missing:?}");
}
