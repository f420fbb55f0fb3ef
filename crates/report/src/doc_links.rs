//! Doc references on the page become links: every `docs/NAME.md` in the page's text links to
//! that file of the workspace the report was built from, relative to the report directory.
use std::path::{Component, Path, PathBuf};

/// The workspace's `docs/` directory (the one this crate was built in).
fn docs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs")
}

/// `to` relative to the directory `from` (both made absolute), or `to` itself when they
/// share no root.
fn relative(from: &Path, to: &Path) -> PathBuf {
    let (Ok(from), Ok(to)) = (from.canonicalize(), to.canonicalize()) else {
        return to.to_path_buf();
    };
    let (a, b): (Vec<Component>, Vec<Component>) =
        (from.components().collect(), to.components().collect());
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    if common == 0 {
        return to;
    }
    let mut out = PathBuf::new();
    for _ in common..a.len() {
        out.push("..");
    }
    for c in &b[common..] {
        out.push(c.as_os_str());
    }
    out
}

/// The length of a `docs/NAME.md` reference at the start of `s` (NAME: letters, digits,
/// `-`, `_`, `/`), if there is one.
fn reference_len(s: &str) -> Option<usize> {
    let rest = s.strip_prefix("docs/")?;
    let name = rest
        .find(|c: char| !(c.is_ascii_alphanumeric() || "-_/.".contains(c)))
        .unwrap_or(rest.len());
    let name = &rest[..name];
    let end = name.find(".md")? + 3;
    (end > 3).then_some(5 + end)
}

/// `html` with every `docs/NAME.md` outside tags and existing links wrapped in a link to the
/// workspace's file, relative to the report directory `out`.
pub fn link_docs(html: &str, out: &Path) -> String {
    let base = relative(out, &docs_dir());
    let mut result = String::with_capacity(html.len() + 1024);
    let (mut in_tag, mut in_link) = (false, false);
    let mut i = 0;
    while i < html.len() {
        let rest = &html[i..];
        if !in_tag && !in_link {
            if let Some(n) = reference_len(rest) {
                let target = base.join(&rest[5..n]);
                result.push_str(&format!(
                    "<a href=\"{}\">{}</a>",
                    target.display(),
                    &rest[..n]
                ));
                i += n;
                continue;
            }
        }
        let c = rest.chars().next().expect("not at the end");
        match c {
            '<' => {
                in_tag = true;
                if rest.starts_with("<a ") {
                    in_link = true;
                } else if rest.starts_with("</a>") {
                    in_link = false;
                }
            }
            '>' => in_tag = false,
            _ => {}
        }
        result.push(c);
        i += c.len_utf8();
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn references_in_text_become_links_and_attributes_stay() {
        let out = std::env::temp_dir();
        let html = "<p>See docs/scenes.md.</p><img alt=\"docs/x.md\"><a href=\"#a\">docs/y.md</a>";
        let linked = link_docs(html, &out);
        let href = relative(&out, &docs_dir()).join("scenes.md");
        assert!(
            linked.starts_with(&format!(
                "<p>See <a href=\"{}\">docs/scenes.md</a>.</p>",
                href.display()
            )),
            "{linked}"
        );
        assert!(linked.ends_with("<img alt=\"docs/x.md\"><a href=\"#a\">docs/y.md</a>"));
        assert!(out.join(href).exists());
    }
}
