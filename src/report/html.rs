//! `report.html`: one self-contained page per run, readable offline in any browser: the run's
//! identity and status, the claims table (pass and fail coloured), the metrics per joint, the
//! figures embedded as data URIs, the video when one was rendered, and the resolved config.
//! No script, no network, no external file but the optional video beside it.
//!
//! The page is built from what the run wrote (`summary.json` and its figures), so it says
//! nothing the files do not, and `smfel render` can rebuild it once the video exists.

use std::fmt::Write;

use base64::Engine;
use serde_json::Value;

/// The figures a run's page shows, in this order, when the folder holds them.
pub const FIGURES: &[(&str, &str)] = &[
    ("fig4_tracking.png", "Fig. 4: tracking, torques"),
    ("fig5_phase.png", "Fig. 5: phase plane"),
    ("network.png", "The networks"),
    ("long_horizon.png", "The long horizon"),
];

/// Escapes `text` for HTML content and attribute values.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

pub(super) const STYLE: &str =
    "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;\
color:#222}table{border-collapse:collapse;margin:1em 0}th,td{border:1px solid #ccc;\
padding:.3em .6em;text-align:left;font-size:.92em}th{background:#f3f3f3}\
td.pass{background:#d8f5d8}td.fail{background:#f8d4d4}td.na{background:#eee;color:#666}\
img,video{max-width:100%;border:1px solid #ddd}pre{background:#f7f7f7;padding:1em;\
overflow-x:auto;font-size:.85em}h1{font-size:1.5em}code{background:#f3f3f3}";

fn text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Null => "—".into(),
        Value::Number(n) => {
            let x = n.as_f64().unwrap_or(f64::NAN);
            if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e5) {
                format!("{x:.4e}")
            } else if n.is_f64() {
                format!("{x:.6}")
                    .trim_end_matches('0')
                    .trim_end_matches('.')
                    .to_string()
            } else {
                n.to_string()
            }
        }
        other => other.to_string(),
    }
}

/// The page of a run: `summary` is its `summary.json`; `file(name)` returns the bytes of a
/// file of the run's folder, if it has one (the figures; the video is linked, not embedded).
pub fn run_page(summary: &Value, file: impl Fn(&str) -> Option<Vec<u8>>) -> String {
    let get = |k: &str| summary.get(k).map(text).unwrap_or_else(|| "—".into());
    let controller = summary
        .pointer("/config/sim/controller")
        .map(text)
        .unwrap_or_else(|| "—".into());
    let status = summary
        .pointer("/status/state")
        .map(text)
        .unwrap_or_else(|| "—".into());
    let title = format!("smfel: {controller} on {}", get("model"));
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\
         <title>{}</title><style>{STYLE}</style></head><body>\n<h1>{}</h1>\n",
        escape(&title),
        escape(&title)
    );
    let _ = writeln!(
        h,
        "<table id=\"run\"><tr><th>model</th><td>{}</td></tr><tr><th>preset</th><td>{}</td></tr>\
         <tr><th>plant</th><td>{}</td></tr><tr><th>status</th><td>{}</td></tr>\
         <tr><th>simulated</th><td>{} s ({} rows)</td></tr><tr><th>joints</th><td>{}</td></tr>\
         <tr><th>versions</th><td>smfel {}, MuJoCo {}</td></tr></table>",
        escape(&get("model")),
        escape(&get("preset")),
        escape(&get("plant")),
        escape(&status),
        escape(&get("simulated_s")),
        escape(&get("rows")),
        escape(
            &summary
                .get("joints")
                .and_then(Value::as_array)
                .map(|j| j.iter().map(text).collect::<Vec<_>>().join(", "))
                .unwrap_or_default()
        ),
        escape(&get("smfel_version")),
        escape(&get("mujoco_version")),
    );
    claims(&mut h, summary);
    metrics(&mut h, summary);
    for (png, caption) in FIGURES {
        // The figure in the format the run drew it (`log.figures`): PNG and SVG embedded, a
        // PDF linked (browsers do not show one in an <img>).
        let stem = png.trim_end_matches(".png");
        let svg = format!("{stem}.svg");
        let pdf = format!("{stem}.pdf");
        let embedded = file(png)
            .map(|b| (png.to_string(), "image/png", b))
            .or_else(|| file(&svg).map(|b| (svg, "image/svg+xml", b)));
        if let Some((name, mime, bytes)) = embedded {
            let _ = writeln!(
                h,
                "<h2>{}</h2>\n<figure><img alt=\"{}\" src=\"data:{mime};base64,{}\">\
                 <figcaption><code>{}</code></figcaption></figure>",
                escape(caption),
                escape(caption),
                base64::engine::general_purpose::STANDARD.encode(bytes),
                escape(&name)
            );
        } else if file(&pdf).is_some() {
            let _ = writeln!(
                h,
                "<h2>{}</h2>\n<p><a href=\"{}\"><code>{}</code></a> (PDF, beside this page).</p>",
                escape(caption),
                escape(&pdf),
                escape(&pdf)
            );
        }
    }
    if file("video.mp4").is_some() {
        let _ = writeln!(
            h,
            "<h2>Video</h2>\n<video controls muted src=\"video.mp4\"></video>\
             <p><code>video.mp4</code>, beside this page (<code>smfel render</code>).</p>"
        );
    }
    if let Some(design) = summary.get("design").filter(|d| !d.is_null()) {
        // `"auto"`: every derived number per joint and the quantities it came from.
        let json = serde_json::to_string_pretty(design).unwrap_or_default();
        let _ = writeln!(
            h,
            "<h2>Derived design</h2>\n<p>The numbers <code>\"auto\"</code> derived from the arm \
             and the reference, per joint, with the quantities they came from (the \
             <code>design</code> of <code>summary.json</code>).</p><pre id=\"design\">{}</pre>",
            escape(&json)
        );
    }
    if let Some(config) = summary.get("config") {
        let json = serde_json::to_string_pretty(config).unwrap_or_default();
        let _ = writeln!(
            h,
            "<h2>Config</h2>\n<p>As resolved and applied (the <code>config</code> of \
             <code>summary.json</code>).</p><pre id=\"config\">{}</pre>",
            escape(&json)
        );
    }
    h.push_str("</body></html>\n");
    h
}

fn claims(h: &mut String, summary: &Value) {
    let Some(claims) = summary.get("claims").and_then(Value::as_array) else {
        return;
    };
    h.push_str(
        "<h2>Claims</h2>\n<table id=\"claims\"><tr><th>claim</th><th>joint</th><th>paper</th>\
         <th>this run</th><th>verdict</th></tr>\n",
    );
    for c in claims {
        let (class, verdict) = match c.get("pass") {
            Some(Value::Bool(true)) => ("pass", "pass"),
            Some(Value::Bool(false)) => ("fail", "FAIL"),
            _ => ("na", "n/a"),
        };
        let field = |k: &str| escape(&c.get(k).map(text).unwrap_or_default());
        let _ = writeln!(
            h,
            "<tr class=\"claim\"><td>{}</td><td>{}</td><td>{}</td><td>{}</td>\
             <td class=\"{class}\">{verdict}</td></tr>",
            field("claim"),
            field("joint"),
            field("paper"),
            field("this_run"),
        );
    }
    h.push_str("</table>\n");
}

/// The metrics most readers look for first, per joint.
const METRICS: &[(&str, &str)] = &[
    ("rms_e_after_rad", "RMS e after the transient (rad)"),
    ("max_abs_e_after_rad", "max |e| after the transient (rad)"),
    ("rms_e_end_rad", "RMS e, last window (rad)"),
    ("tau_c_share_after", "RMS(τc)/RMS(τ) after the transient"),
    ("tau_c_eliminated_from_s", "τc eliminated from (s)"),
    ("max_abs_tau_after_nm", "max |τ| after the transient (N m)"),
    ("std_dtau_after_nm", "std Δτ after the transient (N m)"),
];

fn metrics(h: &mut String, summary: &Value) {
    let Some(joints) = summary.get("metrics").and_then(Value::as_array) else {
        return;
    };
    h.push_str("<h2>Metrics</h2>\n<table id=\"metrics\"><tr><th>metric</th>");
    for j in 1..=joints.len() {
        let _ = write!(h, "<th>joint {j}</th>");
    }
    h.push_str("</tr>\n");
    for (key, label) in METRICS {
        let _ = write!(h, "<tr><td>{}</td>", escape(label));
        for joint in joints {
            let _ = write!(
                h,
                "<td>{}</td>",
                escape(&joint.get(*key).map(text).unwrap_or_else(|| "—".into()))
            );
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn claims_are_coloured_and_text_is_escaped() {
        let summary = serde_json::json!({
            "model": "<arm>.xml",
            "claims": [
                {"claim": "a & b", "joint": 1, "paper": "≈ 0", "this_run": "0.1", "pass": true},
                {"claim": "c", "joint": 2, "paper": "x", "this_run": "y", "pass": false},
                {"claim": "d", "joint": null, "paper": "x", "this_run": "y", "pass": null},
            ],
            "metrics": [{"rms_e_after_rad": 0.0012}],
        });
        let page = run_page(&summary, |name| {
            (name == "fig5_phase.png").then(|| vec![1, 2, 3])
        });
        assert!(page.contains("&lt;arm&gt;.xml") && !page.contains("<arm>"));
        assert!(page.contains("a &amp; b"));
        assert_eq!(page.matches("<tr class=\"claim\">").count(), 3);
        assert_eq!(page.matches("class=\"pass\"").count(), 1);
        assert_eq!(page.matches("class=\"fail\"").count(), 1);
        assert_eq!(page.matches("class=\"na\"").count(), 1);
        // One figure, embedded; none of the absent ones; no video.
        assert!(page.contains("data:image/png;base64,AQID"));
        assert_eq!(page.matches("<img").count(), 1);
        assert!(!page.contains("<video"));
        assert!(page.contains("<td>0.0012</td>"));
    }

    #[test]
    fn a_derived_design_is_shown_and_none_without_it() {
        let with = serde_json::json!({"design": {"joints": [{"kp": 45.0}]}, "config": {}});
        let page = run_page(&with, |_| None);
        assert!(page.contains("<h2>Derived design</h2>") && page.contains("&quot;kp&quot;: 45.0"));
        let without = serde_json::json!({"design": null, "config": {}});
        assert!(!run_page(&without, |_| None).contains("Derived design"));
    }

    #[test]
    fn svg_figures_are_embedded_and_pdf_figures_linked() {
        let summary = serde_json::json!({"model": "arm.xml"});
        let page = run_page(&summary, |name| match name {
            "fig4_tracking.svg" => Some(b"<svg/>".to_vec()),
            "fig5_phase.pdf" => Some(b"%PDF".to_vec()),
            _ => None,
        });
        assert!(
            page.contains("data:image/svg+xml;base64,PHN2Zy8+"),
            "{page}"
        );
        assert!(page.contains("<code>fig4_tracking.svg</code>"));
        assert!(page.contains("<a href=\"fig5_phase.pdf\">"));
        assert_eq!(page.matches("<img").count(), 1);
    }
}
