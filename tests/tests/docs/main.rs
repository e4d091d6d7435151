//! The docs hold together: every relative link of README.md and of docs/ (the reference pages
//! and the studies) names a file that exists, and every `#anchor` in it names a heading of the
//! page it points to, as GitHub makes a heading's anchor.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("tests/ sits in the repository").to_path_buf()
}

/// Every markdown file of `dir`, depth first.
fn markdown_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> =
        std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())).map(|e| e.expect("a readable entry").path()).collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            markdown_files(&path, out);
        } else if path.extension().is_some_and(|x| x == "md") {
            out.push(path);
        }
    }
}

/// The text of a page without its fenced code blocks, where `](` is not a link.
fn prose(text: &str) -> String {
    let mut out = String::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
        } else if !fenced {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

/// The targets of the page's `[text](target)` links.
fn link_targets(prose: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = prose;
    while let Some(at) = rest.find("](") {
        let after = &rest[at + 2..];
        if let Some(end) = after.find(')') {
            let target = &after[..end];
            if !target.is_empty() && !target.contains(char::is_whitespace) {
                out.push(target.to_string());
            }
        }
        rest = after;
    }
    out
}

/// A heading's anchor as GitHub makes it: lower case, punctuation dropped (but `-` and `_`),
/// spaces as `-`.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .chars()
        .filter(|c| c.is_alphanumeric() || matches!(c, '-' | '_' | ' '))
        .flat_map(char::to_lowercase)
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The anchors of a page's headings, a repeated one also with GitHub's `-1`, `-2` suffixes.
fn anchors(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in prose(text).lines() {
        let hashes = line.chars().take_while(|&c| c == '#').count();
        if hashes == 0 || !line[hashes..].starts_with(' ') {
            continue;
        }
        let base = slug(&line[hashes..]);
        let mut name = base.clone();
        let mut n = 0;
        while out.contains(&name) {
            n += 1;
            name = format!("{base}-{n}");
        }
        out.insert(name);
    }
    out
}

/// What is wrong with the links of `page`, one line each.
fn broken_links(page: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(page).unwrap_or_else(|e| panic!("{}: {e}", page.display()));
    let mut problems = Vec::new();
    for target in link_targets(&prose(&text)) {
        if target.contains("://") || target.starts_with("mailto:") {
            continue;
        }
        let (path, anchor) = match target.split_once('#') {
            Some((p, a)) => (p, Some(a)),
            None => (target.as_str(), None),
        };
        let file = if path.is_empty() { page.to_path_buf() } else { page.parent().expect("a page has a folder").join(path) };
        if !file.exists() {
            problems.push(format!("{}: links {target}, and {} does not exist", page.display(), file.display()));
            continue;
        }
        if let Some(anchor) = anchor
            && file.extension().is_some_and(|x| x == "md")
        {
            let there = std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
            if !anchors(&there).contains(anchor) {
                problems.push(format!("{}: links {target}, and {} has no heading #{anchor}", page.display(), file.display()));
            }
        }
    }
    problems
}

#[test]
fn every_link_of_the_docs_names_a_file_and_a_heading_that_exist() {
    let root = repo_root();
    let mut pages = vec![root.join("README.md")];
    markdown_files(&root.join("docs"), &mut pages);
    assert!(pages.len() > 10, "README.md and the pages of docs/: found {}", pages.len());
    let problems: Vec<String> = pages.iter().flat_map(|p| broken_links(p)).collect();
    assert!(problems.is_empty(), "{} broken links:\n{}", problems.len(), problems.join("\n"));
}

#[test]
fn a_broken_link_and_a_missing_heading_are_found() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    std::fs::write(dir.path().join("other.md"), "# The other page\n\n## A `key` here, twice\n\n## A `key` here, twice\n").unwrap();
    let page = dir.path().join("page.md");
    std::fs::write(
        &page,
        "[fine](other.md#the-other-page) [second](other.md#a-key-here-twice-1) [gone](missing.md)\n\
         [no heading](other.md#nowhere) [web](https://example.org/x#y)\n\
         ```\n[in code](not-checked.md)\n```\n",
    )
    .unwrap();
    let problems = broken_links(&page);
    assert_eq!(problems.len(), 2, "{problems:?}");
    assert!(problems[0].contains("missing.md") && problems[0].contains("does not exist"), "{}", problems[0]);
    assert!(problems[1].contains("#nowhere"), "{}", problems[1]);
}
