//! The HTML report: rendered from a small synthetic ledger and checked as text.

use granchain::ledger::{Claim, Equation, FigureMeta, Ledger, Provenance, Residual, Verdict};
use std::path::Path;

use granchain::report::{
    claim_anchor, file_links, fmt_num, fmt_opt, fmt_seconds, render, repo_href, LinkBase,
    ReportError, ReportInput,
};

const NASTY: &str = "speed of the <script>alert(\"x\")</script> peak & its width";

fn claim(id: &str, figure: &str, verdict: Verdict) -> Claim {
    Claim {
        id: id.to_string(),
        figure: figure.to_string(),
        paper: Some(0.836),
        value: Some(0.8362417),
        tolerance: Some(2.5e-5),
        verdict,
        definition: format!("definition of {id}"),
        dt: Some(0.01),
        value_dt2: Some(0.8362491),
        dt2: Some(0.005),
        judgement: format!("judgement of {id}"),
        finding: (verdict == Verdict::Differs).then(|| format!("finding of {id}")),
        tolerance_parts: Vec::new(),
    }
}

fn ledger() -> Ledger {
    let mut nasty = claim("cyl.pulse_speed", "fig02", Verdict::Reproduces);
    nasty.definition = NASTY.to_string();
    let mut theory = claim("theory.sph_c0", "theory", Verdict::NotTested);
    theory.value = None;
    theory.tolerance = None;
    theory.dt = None;
    theory.dt2 = None;
    theory.value_dt2 = None;
    let mut differs = claim("sph.t_abrupt_drop", "fig07", Verdict::Differs);
    differs.finding = Some("drop at 7.9/gamma, not <8.3> & earlier".to_string());
    Ledger {
        provenance: Provenance {
            tool: "granchain".into(),
            version: "0.1.0".into(),
            git_commit: "0123abcd".into(),
            git_dirty: true,
            date: "2026-05-01T12:00:00Z".into(),
            command: "granchain figures --all".into(),
            quick: false,
            machine: "test-box".into(),
            threads: 2,
            crates: vec![
                ("tera".into(), "2.4.0".into()),
                ("plotters".into(), "0.3.7".into()),
            ],
            mode_notes: vec![],
        },
        claims: vec![
            nasty,
            claim("cyl.width_exponent", "fig02", Verdict::Reproduces),
            claim("sph.pulse_speed", "fig07", Verdict::Reproduces),
            differs,
            claim("cyl.backscatter_c", "fig04", Verdict::Differs),
            theory,
        ],
    }
}

fn meta(id: &str, claims: &[&str]) -> FigureMeta {
    FigureMeta {
        id: id.to_string(),
        title: format!("title of {id}"),
        caption: format!("caption of {id}"),
        equations: vec![Equation {
            label: "eq:airy".into(),
            text: "f'(xi) = N Ai^2(2^{1/3} xi)".into(),
        }],
        residuals: vec![Residual {
            name: format!("{id}.rms"),
            value: 1.234e-6,
            value_dt2: Some(1.3e-6),
            definition: "rms difference & more".into(),
        }],
        claims: claims.iter().map(|s| s.to_string()).collect(),
        command: format!("granchain figure {id}"),
        source: format!("src/stages/{id}.rs"),
        data: format!("data/{id}.parquet"),
        images: vec![format!("figures/{id}.png"), format!("figures/{id}.svg")],
        dt: 0.01,
        dt2: 0.005,
        notes: vec![format!("note of {id}")],
        wall_seconds: 12.5,
        quick: false,
        params: serde_json::Value::Null,
    }
}

fn figures() -> Vec<FigureMeta> {
    vec![
        meta("fig02", &["cyl.pulse_speed", "cyl.width_exponent"]),
        meta("fig07", &["sph.pulse_speed", "sph.t_abrupt_drop"]),
    ]
}

fn input(ledger: &Ledger, quick: bool) -> ReportInput<'_> {
    ReportInput {
        ledger,
        figures: figures(),
        expected_figures: vec!["fig01".into(), "fig02".into(), "fig07".into()],
        stage_walls: vec![("fig02".into(), 12.5), ("fig07".into(), 70.0)],
        quick,
    }
}

fn page() -> String {
    let l = ledger();
    render(&input(&l, false)).expect("render")
}

/// The text from the element with `id="<id>"` to the first `</end>` after it.
fn block<'a>(html: &'a str, id: &str, end: &str) -> &'a str {
    let start = html
        .find(&format!("id=\"{id}\""))
        .unwrap_or_else(|| panic!("no element with id {id}"));
    let rest = &html[start..];
    let stop = rest
        .find(&format!("</{end}>"))
        .unwrap_or_else(|| panic!("no </{end}> after id {id}"));
    &rest[..stop]
}

fn count_text(html: &str, id: &str) -> String {
    let b = block(html, id, "span");
    b.split_once('>').expect("tag end").1.to_string()
}

#[test]
fn ledger_table_has_a_row_per_claim() {
    let html = page();
    let table = block(&html, "ledger", "table");
    let l = ledger();
    for c in &l.claims {
        let row = format!("<tr id=\"{}\"", claim_anchor(&c.id));
        assert!(table.contains(&row), "ledger table lacks row {row}");
    }
    assert_eq!(table.matches("<tr id=").count(), l.claims.len());
    // The verdicts are styled by class; missing values are a dash.
    assert!(table.contains("class=\"verdict v-differs\""));
    assert!(table.contains("class=\"verdict v-not-tested\""));
    let theory = block(table, &claim_anchor("theory.sph_c0"), "tr");
    assert!(theory.contains("<td class=\"num\">—</td>"), "{theory}");
    // Numbers are formatted: 4 significant digits, scientific when small.
    let speed = block(table, &claim_anchor("sph.pulse_speed"), "tr");
    assert!(speed.contains(">0.8362<"), "{speed}");
    assert!(speed.contains(">2.5e-5<"), "{speed}");
}

#[test]
fn summary_counts_match_the_verdicts() {
    let html = page();
    assert_eq!(count_text(&html, "count-reproduces"), "3");
    assert_eq!(count_text(&html, "count-differs"), "2");
    assert_eq!(count_text(&html, "count-not-tested"), "1");
    assert_eq!(count_text(&html, "count-figures"), "2 of 3");
    assert!(html.contains("figures regenerated"));
    assert!(!html.contains("figures reproduced"));
}

#[test]
fn figures_count_as_reproduced_only_when_every_claim_reproduces() {
    // fig02's two claims reproduce; fig07 has one that differs; fig05 has none.
    let l = ledger();
    let mut inp = input(&l, false);
    inp.figures.push(meta("fig05", &[]));
    let html = render(&inp).unwrap();
    assert_eq!(count_text(&html, "count-figures-reproduced"), "1 of 2");
    let head = block(&html, "summary", "ul");
    assert!(head.contains("no claims: fig05"), "{head}");
    // A claim the ledger lacks does not count as reproduced.
    let mut inp = input(&l, false);
    inp.figures[0].claims.push("cyl.not_measured".into());
    let html = render(&inp).unwrap();
    assert_eq!(count_text(&html, "count-figures-reproduced"), "0 of 2");
}

#[test]
fn findings_list_exactly_the_differing_claims() {
    let html = page();
    let findings = block(&html, "findings", "section");
    let l = ledger();
    for c in &l.claims {
        let entry = format!("id=\"finding-{}\"", claim_anchor(&c.id));
        assert_eq!(
            findings.contains(&entry),
            c.verdict == Verdict::Differs,
            "finding entry for {}",
            c.id
        );
    }
    assert_eq!(findings.matches("class=\"finding\"").count(), 2);
    assert!(findings.contains("finding of cyl.backscatter_c"));
    assert!(findings.contains("judgement of cyl.backscatter_c"));
    assert!(findings.contains("not &lt;8.3&gt; &amp; earlier"));
}

#[test]
fn no_findings_says_so() {
    let mut l = ledger();
    for c in &mut l.claims {
        if c.verdict == Verdict::Differs {
            c.verdict = Verdict::Reproduces;
        }
    }
    let html = render(&input(&l, false)).unwrap();
    let findings = block(&html, "findings", "section");
    assert!(findings.contains("No claim differs"));
    assert!(!findings.contains("class=\"finding\""));
}

#[test]
fn missing_expected_figure_is_flagged() {
    let html = page();
    let missing = block(&html, "fig01", "section");
    assert!(missing.starts_with("id=\"fig01\""));
    assert!(missing.contains("missing"), "{missing}");
    assert!(html.contains("<section class=\"figure missing\" id=\"fig01\">"));
    assert!(html.contains("<section class=\"figure\" id=\"fig02\">"));
    assert!(html.contains("<section class=\"figure\" id=\"fig07\">"));
    assert!(html.contains("missing: fig01"));
}

#[test]
fn data_text_is_escaped() {
    let html = page();
    assert!(!html.contains("<script"), "unescaped <script> in the page");
    assert!(html.contains(
        "speed of the &lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt; peak &amp; its width"
    ));
    assert!(html.contains("rms difference &amp; more"));
    assert!(!html.contains("rms difference & more"));
}

#[test]
fn every_image_is_linked_relative_to_the_report_directory() {
    let html = page();
    for f in figures() {
        for path in &f.images {
            if path.ends_with(".svg") {
                assert!(
                    html.contains(&format!("<a href=\"../{path}\">")),
                    "no link to {path}"
                );
            } else {
                assert!(
                    html.contains(&format!("<img src=\"../{path}\"")),
                    "no <img> for {path}"
                );
            }
        }
        let section = block(&html, &f.id, "section");
        assert!(section.contains(&format!("alt=\"{}: {}\"", f.id, f.title)));
        assert!(section.contains(&format!("href=\"../{}\"", f.source)));
        assert!(section.contains(&format!("href=\"../{}\"", f.data)));
        assert!(section.contains(&format!("<code class=\"cmd\">{}</code>", f.command)));
    }
}

#[test]
fn figure_section_shows_theory_residuals_claims_and_convergence() {
    let html = page();
    let s = block(&html, "fig07", "section");
    assert!(s.contains("caption of fig07"));
    assert!(s.contains("eq:airy"));
    assert!(s.contains("f&#39;(xi) = N Ai^2(2^{1/3} xi)"));
    assert!(s.contains("fig07.rms"));
    assert!(s.contains(">1.234e-6<") && s.contains(">1.3e-6<"));
    assert!(s.contains(&format!("href=\"#{}\"", claim_anchor("sph.t_abrupt_drop"))));
    // Convergence: value at dt, value at dt2 and their difference.
    assert!(s.contains(">0.8362<") && s.contains(">7.4e-6<"), "{s}");
    assert!(s.contains("note of fig07"));
    assert!(s.contains("wall time: 12.5 s"));
}

#[test]
fn quick_mode_shows_a_banner() {
    let l = ledger();
    assert!(!render(&input(&l, false))
        .unwrap()
        .contains("id=\"quick-banner\""));
    assert!(render(&input(&l, true))
        .unwrap()
        .contains("id=\"quick-banner\""));
}

#[test]
fn quick_banner_states_only_the_runs_mode_notes() {
    // No notes: one sentence, and no number typed by the template.
    let l = ledger();
    let html = render(&input(&l, true)).unwrap();
    let banner = block(&html, "quick-banner", "div");
    assert!(
        banner.contains("shortened runs for the CI check. Its numbers"),
        "{banner}"
    );
    assert!(!banner.chars().any(|c| c.is_ascii_digit()), "{banner}");
    // Notes: each one listed, escaped, in order; also under provenance.
    let mut l = ledger();
    l.provenance.mode_notes = vec![
        "frictionless runs end at t = 1000".into(),
        "friction runs end at gamma t = 20 or t < 4000 & no later".into(),
    ];
    let html = render(&input(&l, true)).unwrap();
    let banner = block(&html, "quick-banner", "div");
    assert!(banner.contains(
        "<li>frictionless runs end at t = 1000</li><li>friction runs end at gamma t = 20 or t &lt; 4000 &amp; no later</li>"
    ), "{banner}");
    let p = block(&html, "provenance", "section");
    assert!(
        p.contains("frictionless runs end at t = 1000; friction runs"),
        "{p}"
    );
}

#[test]
fn provenance_and_generator() {
    let html = page();
    assert!(html.contains(
        "<meta name=\"generator\" content=\"granchain 0.1.0 (commit 0123abcd, dirty)\">"
    ));
    let comment = &html[html.find("<!--").unwrap()..html.find("-->").unwrap()];
    assert!(comment.contains("Generated by granchain 0.1.0"));
    assert!(
        !comment[4..].contains("--"),
        "a -- inside the comment: {comment}"
    );
    let p = block(&html, "provenance", "section");
    for text in [
        "0123abcd",
        "dirty",
        "test-box",
        "2.4.0",
        "plotters",
        "1 min 10 s",
        "1 min 23 s",
    ] {
        assert!(p.contains(text), "provenance lacks {text}");
    }
}

#[test]
fn duplicate_claim_ids_are_an_error() {
    let mut l = ledger();
    l.claims
        .push(claim("sph.pulse_speed", "fig07", Verdict::Reproduces));
    let err = render(&input(&l, false)).unwrap_err();
    assert!(matches!(err, ReportError::DuplicateClaim(ref id) if id == "sph.pulse_speed"));
    assert!(err.to_string().starts_with("duplicate claim id"));
}

#[test]
fn absolute_image_path_is_an_error() {
    let l = ledger();
    let mut inp = input(&l, false);
    inp.figures[0].images[0] = "/tmp/fig02.png".into();
    assert!(matches!(render(&inp), Err(ReportError::NotRelative(_))));
}

#[test]
fn repo_href_prefixes_and_encodes() {
    assert_eq!(
        repo_href("figures/a.png").unwrap().as_deref(),
        Some("../figures/a.png")
    );
    assert_eq!(
        repo_href("./figures/a b.png").unwrap().as_deref(),
        Some("../figures/a%20b.png")
    );
    assert_eq!(repo_href("").unwrap(), None);
    assert!(repo_href("https://example.org/a.png").is_err());
    assert!(repo_href("C:/a.png").is_err());
}

#[test]
fn number_formatting() {
    assert_eq!(fmt_num(0.836), "0.836");
    assert_eq!(fmt_num(0.8362417), "0.8362");
    assert_eq!(fmt_num(1.0), "1");
    assert_eq!(fmt_num(-5.0 / 6.0), "-0.8333");
    assert_eq!(fmt_num(2.4312), "2.431");
    assert_eq!(fmt_num(15.66), "15.66");
    assert_eq!(fmt_num(1234.56), "1235");
    assert_eq!(fmt_num(99999.0), "99999");
    assert_eq!(fmt_num(99999.7), "1e5");
    assert_eq!(fmt_num(123456.0), "1.235e5");
    assert_eq!(fmt_num(0.001), "0.001");
    assert_eq!(fmt_num(0.00099996), "1e-3");
    assert_eq!(fmt_num(2.5e-5), "2.5e-5");
    assert_eq!(fmt_num(-1.23456e-9), "-1.235e-9");
    assert_eq!(fmt_num(0.0), "0");
    assert_eq!(fmt_num(-0.0), "0");
    assert_eq!(fmt_num(f64::NAN), "NaN");
    assert_eq!(fmt_num(f64::NEG_INFINITY), "-∞");
    assert_eq!(fmt_opt(None), "—");
    assert_eq!(fmt_opt(Some(0.25)), "0.25");
    assert_eq!(fmt_seconds(0.4234), "0.42 s");
    assert_eq!(fmt_seconds(42.25), "42.2 s");
    assert_eq!(fmt_seconds(125.0), "2 min 05 s");
    assert_eq!(fmt_seconds(3720.0), "1 h 02 min");
}

/// Every `href="../…"` and `src="../…"` of a page.
fn relative_links(html: &str) -> std::collections::BTreeSet<String> {
    let mut out = std::collections::BTreeSet::new();
    for attr in ["href=\"", "src=\""] {
        for (i, _) in html.match_indices(attr) {
            let rest = &html[i + attr.len()..];
            let value = &rest[..rest.find('"').unwrap()];
            if value.starts_with("../") {
                out.insert(value.to_string());
            }
        }
    }
    out
}

#[test]
fn file_links_are_exactly_the_files_the_page_links() {
    let html = page();
    let links = file_links(&figures()).unwrap();
    let listed: std::collections::BTreeSet<String> = links.iter().map(|l| l.href.clone()).collect();
    assert_eq!(listed, relative_links(&html));
    // Outputs are looked up under the output root, stage sources under the
    // repository.
    let (out, repo) = (Path::new("/o"), Path::new("/r"));
    let source = links.iter().find(|l| l.what == "stage source").unwrap();
    assert_eq!(source.base, LinkBase::Repository);
    assert_eq!(
        source.location(out, repo),
        Path::new("/r/src/stages/fig02.rs")
    );
    let data = links.iter().find(|l| l.what == "data").unwrap();
    assert_eq!(data.location(out, repo), Path::new("/o/data/fig02.parquet"));
    assert_eq!(links.iter().filter(|l| l.what == "image").count(), 4);
}

#[test]
fn a_stage_source_with_prose_is_listed_as_given() {
    // The figure metadata once carried prose in its source path; the page then
    // linked "…rs%20(shared%20code…)", which no file answers. The link list
    // shows the path as given, so that the check can name it.
    let mut figs = figures();
    figs[0].source = "src/a.rs (shared code in src/b.rs)".into();
    let links = file_links(&figs).unwrap();
    let s = links.iter().find(|l| l.what == "stage source").unwrap();
    assert_eq!(s.path, "src/a.rs (shared code in src/b.rs)");
    assert_eq!(s.href, "../src/a.rs%20%28shared%20code%20in%20src/b.rs%29");
}

#[test]
fn committed_report_links_existing_sources_and_images() {
    // The report in the repository (report/index.html, made from the committed
    // data/) links each stage source and image; every one must be a file of
    // the repository. (Data tables are outputs of `make figures`, not kept in
    // the repository: `granchain check` looks those up in the run's output.)
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut metas: Vec<FigureMeta> = std::fs::read_dir(repo.join("data"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with(".meta.json"))
        .map(|p| serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap())
        .collect();
    metas.sort_by(|a, b| a.id.cmp(&b.id));
    assert!(!metas.is_empty());
    let broken: Vec<String> = file_links(&metas)
        .unwrap()
        .iter()
        .filter(|l| l.what != "data" && !l.location(repo, repo).is_file())
        .map(|l| format!("{}: {} {:?}", l.figure, l.what, l.path))
        .collect();
    assert!(broken.is_empty(), "links to no file: {broken:#?}");
}

/// The space-time picture goes into the findings section, linked to its own
/// section, when the run made it; without it the findings have no picture.
#[test]
fn the_findings_show_the_space_time_picture_when_it_exists() {
    let l = ledger();
    assert!(!page().contains("findings-picture"));
    let mut inp = input(&l, false);
    inp.figures
        .push(meta(granchain::report::FINDINGS_PICTURE, &[]));
    let html = render(&inp).unwrap();
    let findings = block(&html, "findings", "section");
    let picture = block(findings, "findings-picture", "figure");
    assert!(
        picture.contains("src=\"../figures/spacetime.png\""),
        "{picture}"
    );
    assert!(picture.contains("href=\"#spacetime\""), "{picture}");
}
