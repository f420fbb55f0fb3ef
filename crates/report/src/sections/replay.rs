//! The replay: the cloth and the chain animated in the page, two methods side by side.
use super::{scene, Context, Section};
use crate::html::{command, dt_flag, escape};
use crate::numbers::format_number;
use crate::runs::trace;
use crate::ReportError;
use serde::Serialize;
use timestep_integrators::by_name;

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
    /// First step each run met the divergence rule.
    pub diverged_step: [Option<usize>; 2],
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
    /// Screen window `[x0, x1, y0, y1]` of the oblique view of the first run.
    window: [f64; 4],
    runs: Vec<RunData>,
}

/// Oblique view: screen x = x + 0.4 z, screen y = y - 0.3 z (the cloth starts flat in x-z).
fn view(p: &[f64]) -> (f64, f64) {
    (p[0] + 0.4 * p[2], p[1] - 0.3 * p[2])
}

const SCRIPT: &str = r#"
(function () {
  var data = JSON.parse(document.getElementById('replay-data').textContent);
  var canvases = document.querySelectorAll('canvas[data-scene]');
  var frame = 0, playing = true;
  function draw() {
    canvases.forEach(function (c) {
      var s = data.scenes[+c.dataset.scene], run = s.runs[+c.dataset.run];
      var want = frame % s.frames_total, k = Math.min(want, run.frames.length - 1);
      var x = run.frames[k], g = c.getContext('2d'), w = s.window;
      var sx = c.width / (w[1] - w[0]), sy = c.height / (w[3] - w[2]), sc = Math.min(sx, sy);
      // Clamped a canvas beyond the edges, so an exploding run shows as rays to the border.
      function clamp(v, n) { return Math.max(-n, Math.min(2 * n, v)); }
      function px(i) { return clamp((x[3 * i] + 0.4 * x[3 * i + 2] - w[0]) * sc, c.width); }
      function py(i) { return clamp(c.height - (x[3 * i + 1] - 0.3 * x[3 * i + 2] - w[2]) * sc, c.height); }
      g.clearRect(0, 0, c.width, c.height);
      g.strokeStyle = +c.dataset.run === 0 ? '#1f77b4' : '#d62728';
      g.lineWidth = 1;
      g.beginPath();
      s.springs.forEach(function (e) { g.moveTo(px(e[0]), py(e[0])); g.lineTo(px(e[1]), py(e[1])); });
      g.stroke();
      var status = 't = ' + (want * data.dt).toFixed(3) + ' s';
      if (run.diverged_step !== null && want >= run.diverged_step) status += ', diverged at step ' + run.diverged_step;
      if (want > k) status += ', stopped: non-finite';
      g.fillStyle = '#000';
      g.font = '13px sans-serif';
      g.fillText(status, 8, 16);
    });
    document.getElementById('replay-frame').textContent = String(frame);
    document.body.setAttribute('data-replay-frame', String(frame));
  }
  document.getElementById('replay-toggle').addEventListener('click', function () {
    playing = !playing;
    this.textContent = playing ? 'pause' : 'play';
  });
  setInterval(function () { if (playing) { frame += 1; draw(); } }, 1000 / 30);
  draw();
})();
"#;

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
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for f in &runs[0].frames {
            for p in f.chunks_exact(3) {
                let (a, b) = view(p);
                (x0, x1, y0, y1) = (x0.min(a), x1.max(a), y0.min(b), y1.max(b));
            }
        }
        let pad = 0.1 * (x1 - x0).max(y1 - y0).max(1e-3);
        let frames_total = timestep_integrators::step_count(s.t_end, dt) + 1;
        summary.push(SceneReplay {
            scene: name,
            methods: REPLAY_METHODS,
            frames: [runs[0].frames.len(), runs[1].frames.len()],
            diverged_step: [runs[0].diverged_step, runs[1].diverged_step],
        });
        data.push(SceneData {
            scene: name,
            frames_total,
            springs: s.springs.iter().map(|sp| [sp.i, sp.j]).collect(),
            window: [x0 - pad, x1 + pad, y0 - pad, y1 + pad],
            runs,
        });
    }
    let json = serde_json::json!({ "dt": dt, "scenes": data });
    let html = replay_html(dt, &summary, &json);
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

/// The section: the two canvases per scene, the frames as JSON and the player script.
fn replay_html(dt: f64, summary: &[SceneReplay], json: &serde_json::Value) -> String {
    let mut html = format!(
        "<p>The cloth and the chain animated at dt = 1/60 s = {} s (one frame per step, 30 \
         frames per second of wall time), {} on the left, {} on the right at the same dt \
         and the same view (x + 0.4 z across, y - 0.3 z up). Symplectic Euler is far \
         above its stable dt here and blows up; linearized backward Euler holds.</p>\n",
        format_number(dt),
        REPLAY_METHODS[0],
        REPLAY_METHODS[1]
    );
    html.push_str(
        "<p><button id=\"replay-toggle\">pause</button> frame <span id=\"replay-frame\">0</span></p>\n",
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
                "<figure><canvas width=\"440\" height=\"360\" data-scene=\"{k}\" data-run=\"{r}\"></canvas>\
                 <figcaption>{}: {} frames, {}</figcaption></figure>\n",
                escape(method),
                s.frames[r],
                fate
            ));
        }
        html.push_str("</div>\n");
        html.push_str(&command(&format!(
            "timestep run --scene {} --method {} --dt {} --out {}-frames/frame.obj",
            s.scene,
            s.methods[1],
            dt_flag(dt),
            s.scene
        )));
    }
    // `</` cannot appear inside the JSON (numbers and plain names only).
    html.push_str(&format!(
        "<script type=\"application/json\" id=\"replay-data\">{json}</script>\n<script>{SCRIPT}</script>\n"
    ));
    html
}
