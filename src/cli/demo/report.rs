//! `report.md` and `report.html` of `gearvib demo`: per section what it shows, the operating
//! point and ranges, its figures and the findings read from its results.
//!
//! The HTML file embeds every figure as a base64 PNG data URI and carries its own style, so it
//! reads offline, moved or mailed on its own; the Markdown file links the PNGs by relative path
//! (it is read inside the folder).

use std::fmt::Write as _;
use std::path::Path;

/// One figure of a section: a PNG inside the demo folder.
#[derive(Debug, Clone)]
pub struct FigureRef {
    /// Path relative to the demo folder, with `/`.
    pub path: String,
    pub caption: String,
    /// Narrower than the others (square plots such as phase portraits, which at full width
    /// would fill the screen).
    pub half: bool,
}

/// One section of the report: what was run, its figures, what the results show.
#[derive(Debug, Clone, Default)]
pub struct Section {
    pub title: String,
    /// What the section shows: operating point, parameter ranges, grid (one paragraph each).
    pub text: Vec<String>,
    pub figures: Vec<FigureRef>,
    /// Read from the section's results (tables, summaries), one sentence each.
    pub findings: Vec<String>,
    /// Wall-clock time of the section, s.
    pub seconds: f64,
}

impl Section {
    pub fn new(title: impl Into<String>) -> Self {
        Section { title: title.into(), ..Default::default() }
    }

    pub fn text(mut self, paragraph: impl Into<String>) -> Self {
        self.text.push(paragraph.into());
        self
    }

    pub fn figure(mut self, path: impl Into<String>, caption: impl Into<String>) -> Self {
        self.figures.push(FigureRef { path: path.into(), caption: caption.into(), half: false });
        self
    }

    /// A narrower figure (see [`FigureRef::half`]).
    pub fn half_figure(mut self, path: impl Into<String>, caption: impl Into<String>) -> Self {
        self.figures.push(FigureRef { path: path.into(), caption: caption.into(), half: true });
        self
    }

    pub fn finding(&mut self, sentence: impl Into<String>) {
        self.findings.push(sentence.into());
    }
}

/// The report: a heading paragraph and the sections in the order they ran.
#[derive(Debug, Clone)]
pub struct Report {
    pub title: String,
    pub intro: Vec<String>,
    pub sections: Vec<Section>,
}

impl Report {
    /// Markdown with relative image links.
    pub fn markdown(&self) -> String {
        let mut s = format!("# {}\n\n", self.title);
        for p in &self.intro {
            let _ = writeln!(s, "{p}\n");
        }
        s.push_str("## Contents\n\n");
        for (k, sec) in self.sections.iter().enumerate() {
            let _ = writeln!(s, "{}. {} ({:.1} s)", k + 1, sec.title, sec.seconds);
        }
        s.push('\n');
        for (k, sec) in self.sections.iter().enumerate() {
            let _ = writeln!(s, "## {}. {}\n", k + 1, sec.title);
            for p in &sec.text {
                let _ = writeln!(s, "{p}\n");
            }
            for f in &sec.figures {
                let _ = writeln!(s, "![{}]({})\n\n*{}* (`{}`)\n", f.caption, f.path, f.caption, f.path);
            }
            if !sec.findings.is_empty() {
                s.push_str("**Findings** (read from the results):\n\n");
                for f in &sec.findings {
                    let _ = writeln!(s, "- {f}");
                }
                s.push('\n');
            }
        }
        s
    }

    /// Self-contained HTML: figures as data URIs read from `dir`, no external scripts, fonts or
    /// style sheets. A figure that cannot be read is named in its place.
    pub fn html(&self, dir: &Path) -> String {
        let mut s = String::from("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>");
        s.push_str(&escape(&self.title));
        s.push_str(
            "</title>\n<style>\nbody{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;\
             line-height:1.45;color:#222}\nh1{font-size:1.6em}h2{font-size:1.3em;border-bottom:1px solid #ccc;\
             padding-top:.6em}\nfigure{margin:1.2em 0}figure img{width:100%;max-width:900px;border:1px solid #ddd}\n\
             figure.half img{max-width:700px}\n\
             figcaption{font-size:.9em;color:#444}\n.findings{background:#f4f7fb;border-left:4px solid #4a78b0;\
             padding:.4em 1em}\ncode{font-size:.9em}\n</style>\n</head>\n<body>\n",
        );
        let _ = writeln!(s, "<h1>{}</h1>", escape(&self.title));
        for p in &self.intro {
            let _ = writeln!(s, "<p>{}</p>", inline(p));
        }
        s.push_str("<h2>Contents</h2>\n<ol>\n");
        for (k, sec) in self.sections.iter().enumerate() {
            let _ = writeln!(s, "<li><a href=\"#s{}\">{}</a> ({:.1} s)</li>", k + 1, escape(&sec.title), sec.seconds);
        }
        s.push_str("</ol>\n");
        for (k, sec) in self.sections.iter().enumerate() {
            let _ = writeln!(s, "<h2 id=\"s{}\">{}. {}</h2>", k + 1, k + 1, escape(&sec.title));
            for p in &sec.text {
                let _ = writeln!(s, "<p>{}</p>", inline(p));
            }
            for f in &sec.figures {
                let img = match std::fs::read(dir.join(&f.path)) {
                    Ok(bytes) => {
                        format!("<img src=\"data:image/png;base64,{}\" alt=\"{}\">", base64(&bytes), escape(&f.caption))
                    }
                    Err(e) => {
                        format!("<p>(figure {} could not be read: {})</p>", escape(&f.path), escape(&e.to_string()))
                    }
                };
                let _ = writeln!(
                    s,
                    "<figure{}>{img}<figcaption>{} (<code>{}</code>)</figcaption></figure>",
                    if f.half { " class=\"half\"" } else { "" },
                    inline(&f.caption),
                    escape(&f.path)
                );
            }
            if !sec.findings.is_empty() {
                s.push_str("<div class=\"findings\"><p><b>Findings</b> (read from the results):</p>\n<ul>\n");
                for f in &sec.findings {
                    let _ = writeln!(s, "<li>{}</li>", inline(f));
                }
                s.push_str("</ul></div>\n");
            }
        }
        s.push_str("</body>\n</html>\n");
        s
    }
}

/// HTML text: `&`, `<`, `>` and `"` escaped.
fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            c => s.push(c),
        }
    }
    s
}

/// Escaped text with the Markdown of the report's own sentences rendered: `code` and **bold**.
fn inline(text: &str) -> String {
    let mut s = String::new();
    for (k, part) in escape(text).split('`').enumerate() {
        if k % 2 == 1 {
            let _ = write!(s, "<code>{part}</code>");
        } else {
            for (j, bit) in part.split("**").enumerate() {
                if j % 2 == 1 {
                    let _ = write!(s, "<b>{bit}</b>");
                } else {
                    s.push_str(bit);
                }
            }
        }
    }
    s
}

/// Standard base64 (RFC 4648 §4, with padding).
pub fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                s.push(ALPHABET[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The test vectors of RFC 4648 §10.
    #[test]
    fn base64_matches_rfc_4648() {
        for (input, out) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(input.as_bytes()), out, "{input}");
        }
        // All 256 byte values: every sextet of the alphabet appears, none out of it.
        let all: Vec<u8> = (0..=255).collect();
        let text = base64(&all);
        assert_eq!(text.len(), 344);
        assert!(text.bytes().all(|c| c.is_ascii_alphanumeric() || c == b'+' || c == b'/' || c == b'='));
    }

    #[test]
    fn html_escapes_text_and_renders_code() {
        assert_eq!(inline("a < b & `c>d` **e**"), "a &lt; b &amp; <code>c&gt;d</code> <b>e</b>");
        let r = Report {
            title: "t <x>".into(),
            intro: vec![],
            sections: vec![Section::new("s").figure("missing.png", "cap")],
        };
        let html = r.html(Path::new("/nonexistent"));
        assert!(html.contains("<title>t &lt;x&gt;</title>") && html.contains("could not be read"));
        assert!(!html.contains("<script") && !html.contains("http"));
    }
}
