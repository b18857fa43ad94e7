//! The report folder: a self-contained HTML page, a JSON summary, JUnit XML.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use base64::Engine as _;

use super::run::{Status, SuiteReport};
use ashlar::error::{Error, Result};

fn write(path: PathBuf, bytes: &[u8]) -> Result<PathBuf> {
    ashlar::output::write_file(&path, bytes)?;
    Ok(path)
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// An `<img>` with the PNG embedded, so the page needs nothing beside it.
fn img(dir: &Path, rel: &Option<String>, alt: &str) -> String {
    let Some(rel) = rel else { return "<span class=none>none</span>".into() };
    match std::fs::read(dir.join(rel)) {
        Ok(bytes) => format!(
            "<a href=\"{}\"><img alt=\"{alt}\" src=\"data:image/png;base64,{}\"></a>",
            escape(rel),
            base64::engine::general_purpose::STANDARD.encode(bytes)
        ),
        Err(_) => "<span class=none>unreadable</span>".into(),
    }
}

pub fn html(report: &SuiteReport, dir: &Path) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!doctype html><meta charset=utf-8><title>Ashlar harness: {}</title><style>\
         body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}\
         td,th{{border:1px solid #ccc;padding:6px;vertical-align:top}}img{{max-width:320px}}\
         .pass{{color:#080}}.fail,.error{{color:#c00;font-weight:bold}}.blessed{{color:#a60}}.none{{color:#999}}\
         </style><h1>Ashlar harness</h1><p>{} on {}: {} passed, {} failed</p>\
         <table><tr><th>scene</th><th>result</th><th>actual</th><th>golden</th><th>FLIP difference</th></tr>",
        escape(&report.suite.display().to_string()),
        escape(&report.suite.display().to_string()),
        escape(&report.device),
        report.passed,
        report.failed
    );
    for r in &report.results {
        let class = match r.status {
            Status::Pass => "pass",
            Status::Fail => "fail",
            Status::Blessed => "blessed",
            Status::Error => "error",
        };
        let metrics = r.metrics.map_or(String::new(), |m| {
            format!(
                "<br>FLIP mean {:.5}, p95 {:.4}, p99 {:.4}, max {:.4}<br>PSNR {:.2} dB, SSIM {:.5}, max abs {}",
                m.flip_mean, m.flip_p95, m.flip_p99, m.flip_max, m.psnr, m.ssim, m.max_abs
            )
        });
        let _ = write!(
            h,
            "<tr><td>{}<br><small>{}</small></td><td><span class={class}>{class}</span><br>{}{metrics}<br>render {:.1} ms</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape(&r.name),
            escape(&r.scene.display().to_string()),
            escape(&r.message),
            r.render_ms,
            img(dir, &r.actual, "actual"),
            img(dir, &r.golden_copy, "golden"),
            img(dir, &r.difference, "difference"),
        );
    }
    h.push_str("</table>\n");
    h
}

pub fn junit(report: &SuiteReport) -> Result<String> {
    use quick_junit::{NonSuccessKind, Report, TestCase, TestCaseStatus, TestSuite};
    let mut suite = TestSuite::new("ashlar harness");
    for r in &report.results {
        let status = match r.status {
            Status::Pass | Status::Blessed => TestCaseStatus::success(),
            Status::Fail => {
                let mut s = TestCaseStatus::non_success(NonSuccessKind::Failure);
                s.set_message(r.message.clone());
                s
            }
            Status::Error => {
                let mut s = TestCaseStatus::non_success(NonSuccessKind::Error);
                s.set_message(r.message.clone());
                s
            }
        };
        let mut case = TestCase::new(r.name.clone(), status);
        case.set_classname(report.suite.display().to_string());
        case.set_time(r.elapsed);
        suite.add_test_case(case);
    }
    let mut rep = Report::new("ashlar");
    rep.add_test_suite(suite);
    rep.to_string().map_err(|e| Error::invalid("JUnit report", e.to_string()))
}

/// Writes index.html, summary.json and junit.xml into `dir`; returns their paths.
pub fn write_report(report: &SuiteReport, dir: &Path) -> Result<Vec<PathBuf>> {
    let json = serde_json::to_string_pretty(report).map_err(|e| Error::invalid("JSON summary", e.to_string()))?;
    Ok(vec![
        write(dir.join("index.html"), html(report, dir).as_bytes())?,
        write(dir.join("summary.json"), json.as_bytes())?,
        write(dir.join("junit.xml"), junit(report)?.as_bytes())?,
    ])
}
