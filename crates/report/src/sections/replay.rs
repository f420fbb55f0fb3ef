//! The replay: the cloth and the chain animated in the page in real time, two methods side by
//! side, each panel with its frame counter and scrubber; the cloth as shaded faces in a
//! perspective view, pinned particles drawn (the player: `replay.js`).
use super::{scene, Context, Section};
use crate::html::{command, dt_flag, escape};
use crate::numbers::format_number;
use crate::runs::trace;
use crate::ReportError;
use serde::Serialize;
use timestep_integrators::by_name;
use timestep_scenes::Scene;

/// The two methods shown: one that holds at 1/60 s and one that fails visibly.
pub const REPLAY_METHODS: [&str; 2] = ["linearized-backward-euler", "symplectic-euler"];

/// One scene's replay.
#[derive(Debug, Clone, Serialize)]
pub struct SceneReplay {
    /// Scene name.
    pub scene: &'static str,
    /// The two methods.
    pub methods: [&'static str; 2],
    /// Frames each run recorded (a run stops at its last finite state).
    pub frames: [usize; 2],
    /// Frames of the whole replay (steps to t_end, plus the initial state).
    pub frames_total: usize,
    /// First step each run met the divergence rule.
    pub diverged_step: [Option<usize>; 2],
    /// The pinned particles (drawn as black squares).
    pub pinned: Vec<usize>,
    /// Faces drawn (quads of the cloth's grid; 0 for the chain, drawn as lines).
    pub faces: usize,
}

/// The replay's figures.
#[derive(Debug, Clone, Serialize)]
pub struct ReplaySummary {
    /// The step (s), also the time between frames.
    pub dt: f64,
    /// Per scene.
    pub scenes: Vec<SceneReplay>,
}

#[derive(Serialize)]
struct RunData {
    method: &'static str,
    diverged_step: Option<usize>,
    frames: Vec<Vec<f64>>,
}

#[derive(Serialize)]
struct SceneData {
    scene: &'static str,
    frames_total: usize,
    springs: Vec<[usize; 2]>,
    pinned: Vec<usize>,
    faces: Vec<[usize; 4]>,
    runs: Vec<RunData>,
}

/// The cloth's quads, from its row-major `n x n` grid (particle `i + n j` at `(i h, 0, j h)`,
/// `crates/scenes`), each `[(i, j), (i+1, j), (i+1, j+1), (i, j+1)]`; none for a scene that
/// is not a `cloth-n` grid. Kept in one function so that the scenes' own face lists can
/// replace it.
pub fn cloth_quads(scene: &Scene) -> Vec<[usize; 4]> {
    let count = scene.system.particles().len();
    let n = (count as f64).sqrt().round() as usize;
    if !scene.name.starts_with("cloth-") || n < 2 || n * n != count {
        return Vec::new();
    }
    let p = |i: usize, j: usize| i + n * j;
    (0..n - 1)
        .flat_map(|j| (0..n - 1).map(move |i| [p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1)]))
        .collect()
}

const SCRIPT: &str = include_str!("replay.js");

/// Run both methods on the cloth and the chain at the frame step and embed the frames.
pub fn build(ctx: &Context) -> Result<(ReplaySummary, Section), ReportError> {
    let dt = ctx.plan.frame_dt;
    let mut summary = Vec::new();
    let mut data = Vec::new();
    for name in [ctx.plan.cloth, ctx.plan.chain] {
        let s = scene(name)?;
        let mut runs = Vec::new();
        for method in REPLAY_METHODS {
            let m = by_name(method)?;
            let t = trace(&s, m.as_ref(), dt, s.t_end, true)?;
            let frames: Vec<Vec<f64>> = t
                .states
                .iter()
                .map(|st| st.x.iter().map(|v| (v * 1e4).round() / 1e4).collect())
                .collect();
            runs.push(RunData {
                method,
                diverged_step: t.summary.diverged_step,
                frames,
            });
        }
        let pinned = s.system.particles().pinned();
        let faces = cloth_quads(&s);
        let frames_total = timestep_integrators::step_count(s.t_end, dt) + 1;
        summary.push(SceneReplay {
            scene: name,
            methods: REPLAY_METHODS,
            frames: [runs[0].frames.len(), runs[1].frames.len()],
            frames_total,
            diverged_step: [runs[0].diverged_step, runs[1].diverged_step],
            pinned: pinned.clone(),
            faces: faces.len(),
        });
        data.push(SceneData {
            scene: name,
            frames_total,
            springs: s.springs.iter().map(|sp| [sp.i, sp.j]).collect(),
            pinned,
            faces,
            runs,
        });
    }
    let json = serde_json::json!({ "dt": dt, "scenes": data });
    let html = replay_html(ctx, &summary, &json)?;
    Ok((
        ReplaySummary {
            dt,
            scenes: summary,
        },
        Section {
            id: "replay",
            title: "Replay: two methods side by side".into(),
            html,
        },
    ))
}

/// The line above a panel: its method, the method's kind and order, the step and settings.
fn panel_title(method: &str, dt: f64) -> Result<String, ReportError> {
    let info = by_name(method)?.info();
    Ok(format!(
        "<p class=\"panel-title\"><b>{}</b> ({}, order {}) at dt = 1/60 s = {} s, \
         default settings</p>",
        escape(method),
        info.kind.as_str(),
        info.order,
        format_number(dt)
    ))
}

/// The section: the two canvases per scene, the frames as JSON and the player script.
fn replay_html(
    ctx: &Context,
    summary: &[SceneReplay],
    json: &serde_json::Value,
) -> Result<String, ReportError> {
    let dt = ctx.plan.frame_dt;
    let mut html = format!(
        "<p>The cloth and the chain animated at dt = 1/60 s = {} s in real time (one frame per \
         step, 60 frames per second of wall time: frame k shows at k dt), {} on the left, {} \
         on the right at the same dt and the same perspective view of each scene. The cloth is \
         drawn as shaded faces of its grid, the chain as its springs; black squares are the \
         pinned particles. Each panel has its frame counter and scrubber: dragging one holds \
         that panel at the frame; play resumes every panel. Symplectic Euler is far above its \
         stable dt here and blows up; linearized backward Euler holds.</p>\n",
        format_number(dt),
        REPLAY_METHODS[0],
        REPLAY_METHODS[1]
    );
    html.push_str(
        "<p><button id=\"replay-toggle\">pause</button> frames played: <span id=\"replay-frame\">0</span></p>\n",
    );
    for (k, s) in summary.iter().enumerate() {
        html.push_str(&format!(
            "<h3><code>{}</code></h3>\n<div class=\"pair\">\n",
            s.scene
        ));
        for (r, method) in s.methods.iter().enumerate() {
            let fate = match s.diverged_step[r] {
                Some(step) => format!("diverged at step {step}"),
                None => "stable".into(),
            };
            html.push_str(&format!(
                "<figure class=\"replay-panel\" data-frame=\"0\">{}<canvas width=\"440\" height=\"360\" \
                 data-scene=\"{k}\" data-run=\"{r}\"></canvas><div><input type=\"range\" min=\"0\" \
                 max=\"{last}\" value=\"0\" aria-label=\"frame of {m} on {scene}\"> <span \
                 class=\"frame\">frame 0 / {last}</span></div><figcaption>{m}: {} frames, {}</figcaption></figure>\n",
                panel_title(method, dt)?,
                s.frames[r],
                fate,
                m = escape(method),
                scene = s.scene,
                last = s.frames_total - 1,
            ));
        }
        html.push_str("</div>\n");
        let runs: Vec<String> = s
            .methods
            .iter()
            .map(|m| {
                format!(
                    "timestep run --scene {scene} --method {m} --dt {} --out {scene}-{m}-frames/frame.obj",
                    dt_flag(dt),
                    scene = s.scene
                )
            })
            .collect();
        html.push_str(&command(&format!(
            "{} (the frames of each panel); timestep report{} --out DIR (this page)",
            runs.join("; "),
            ctx.plan.flag()
        )));
    }
    // `</` cannot appear inside the JSON (numbers and plain names only).
    html.push_str(&format!(
        "<script type=\"application/json\" id=\"replay-data\">{json}</script>\n<script>{SCRIPT}</script>\n"
    ));
    Ok(html)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cloth_quads_are_the_cells_of_the_grid_and_the_chain_has_none() {
        let s = crate::sections::scene("cloth-6").unwrap();
        let quads = cloth_quads(&s);
        assert_eq!(quads.len(), 25);
        let spring = |a: usize, b: usize| {
            s.springs
                .iter()
                .any(|sp| (sp.i, sp.j) == (a, b) || (sp.i, sp.j) == (b, a))
        };
        let x = |i: usize| {
            [
                s.initial.x[3 * i],
                s.initial.x[3 * i + 1],
                s.initial.x[3 * i + 2],
            ]
        };
        let h = 1.0 / 5.0;
        for q in &quads {
            // The four edges are structural springs of rest length h, the diagonals shear.
            for k in 0..4 {
                let (a, b) = (q[k], q[(k + 1) % 4]);
                assert!(spring(a, b), "{q:?}: no spring {a}-{b}");
                let d: f64 = (0..3)
                    .map(|c| (x(a)[c] - x(b)[c]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                assert!((d - h).abs() < 1e-12, "{q:?}: edge {a}-{b} is {d} m");
            }
            assert!(spring(q[0], q[2]) && spring(q[1], q[3]), "{q:?}: diagonals");
        }
        let mut corners: Vec<usize> = quads.iter().flatten().copied().collect();
        corners.sort_unstable();
        corners.dedup();
        assert_eq!(corners.len(), 36, "every particle is a corner");
        assert!(cloth_quads(&crate::sections::scene("chain-8").unwrap()).is_empty());
    }
}
