// One trial of the naturalness study in the browser, as the lab app runs it
// (docs/study-app.md, "A trial"): a blank screen for the inter-trial interval, the fixation
// cross, the stimulus video played `plays` times, then the rating scale: `points` boxes with the
// anchor labels under the ends and the question above, answered with the number keys or by
// clicking a box (with `confirm`: a choice is highlighted and Enter or a second click confirms).
// The scale appears only when the last play has ended; number keys pressed before are ignored
// and counted (early_keys). While the video plays, every requestAnimationFrame callback is
// timed: the browser's frame timing, which natlab cannot lock to vsync as the lab app does.
var jsPsychNatlabRating = (function (jspsych) {
  "use strict";
  const T = jspsych.ParameterType;
  const info = {
    name: "natlab-rating",
    version: "1.0.0",
    parameters: {
      video: { type: T.VIDEO, default: undefined },  // the MP4 (preloaded by the preload plugin)
      stimulus: { type: T.STRING, default: "" },      // stimulus id (the manifest's)
      category: { type: T.STRING, default: "" },
      trial: { type: T.INT, default: 0 },             // 1-based main trial; 0 for practice
      block: { type: T.INT, default: 0 },
      repetition: { type: T.INT, default: 1 },
      phase: { type: T.STRING, default: "main" },     // "main" or "practice"
      plays: { type: T.INT, default: 2 },
      inter_trial_interval_ms: { type: T.INT, default: 1000 },
      fixation_ms: { type: T.INT, default: 500 },
      points: { type: T.INT, default: 5 },
      question: { type: T.STRING, default: "" },
      low_label: { type: T.STRING, default: "" },
      high_label: { type: T.STRING, default: "" },
      confirm: { type: T.BOOL, default: false },
      background: { type: T.STRING, default: "#000000" },
      foreground: { type: T.STRING, default: "#ffffff" },
      playback_rate: { type: T.FLOAT, default: 1 },   // 1 for participants; simulations may play faster
    },
    data: {
      stimulus: { type: T.STRING }, category: { type: T.STRING }, trial: { type: T.INT }, block: { type: T.INT },
      repetition: { type: T.INT }, phase: { type: T.STRING }, rating: { type: T.INT }, response_time_ms: { type: T.FLOAT },
      response_device: { type: T.STRING }, response_key: { type: T.STRING }, early_keys: { type: T.INT }, plays: { type: T.INT },
      stimulus_onset_s: { type: T.FLOAT }, scale_onset_s: { type: T.FLOAT }, response_s: { type: T.FLOAT },
      wall_time: { type: T.STRING }, frames_shown: { type: T.INT }, frames_dropped: { type: T.INT },
      median_frame_interval_ms: { type: T.FLOAT }, max_frame_interval_ms: { type: T.FLOAT },
      video_frames: { type: T.INT }, video_frames_dropped: { type: T.INT }, play_duration_ms: { type: T.FLOAT },
      window_width: { type: T.INT }, window_height: { type: T.INT }, playback_rate: { type: T.FLOAT },
    },
  };

  function esc(s) {
    return String(s).replace(/[&<>"']/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" })[c]);
  }
  function median(v) {
    if (v.length === 0) return null;
    const s = [...v].sort((a, b) => a - b), m = s.length >> 1;
    return s.length % 2 ? s[m] : (s[m - 1] + s[m]) / 2;
  }
  const round = (x, d) => (x === null ? null : Math.round(x * 10 ** d) / 10 ** d);

  // The lab app's layout (experiment/study_app.cpp, scale_layout and draw_scale), in CSS pixels.
  function scaleLayout(width, height, points) {
    const box = Math.floor(Math.min(width / (points * 1.8), height / 7));
    const gap = Math.floor(box * 0.6);
    const left = Math.floor((width - (points * box + (points - 1) * gap)) / 2);
    const top = Math.floor(height * 0.42);
    return { box, gap, left, top, x: (k) => left + (k - 1) * (box + gap) };
  }

  class NatlabRatingPlugin {
    constructor(jsPsych) {
      this.jsPsych = jsPsych;
    }

    trial(display_element, trial, on_load, sim) {
      const api = this.jsPsych.pluginAPI;
      const now = () => performance.now();
      const data = {
        stimulus: trial.stimulus, category: trial.category, trial: trial.trial, block: trial.block,
        repetition: trial.repetition, phase: trial.phase, rating: null, response_time_ms: null, response_device: null,
        response_key: null, early_keys: 0, plays: 0, stimulus_onset_s: null, scale_onset_s: null, response_s: null,
        wall_time: null, frames_shown: 0, frames_dropped: 0, median_frame_interval_ms: null, max_frame_interval_ms: null,
        video_frames: null, video_frames_dropped: null, play_duration_ms: null,
        window_width: window.innerWidth, window_height: window.innerHeight, playback_rate: trial.playback_rate,
      };
      const W = window.innerWidth, H = window.innerHeight;
      display_element.innerHTML =
        `<div class="natlab-stage" style="background:${esc(trial.background)};color:${esc(trial.foreground)}">` +
        `<div class="natlab-fixation" style="display:none"><span style="background:${esc(trial.foreground)}"></span>` +
        `<span style="background:${esc(trial.foreground)}"></span></div>` +
        `<video class="natlab-video" muted playsinline preload="auto" style="display:none"></video>` +
        `<div class="natlab-scale" style="display:none"></div></div>`;
      const stage = display_element.querySelector(".natlab-stage");
      const fixation = stage.querySelector(".natlab-fixation");
      const video = stage.querySelector(".natlab-video");
      const scale = stage.querySelector(".natlab-scale");
      video.muted = true;
      video.src = api.getVideoBuffer(trial.video) || trial.video;
      video.playbackRate = trial.playback_rate;

      // Keys: number keys while the stimulus plays are counted; on the scale they answer.
      let phase = "wait", selected = null, scaleOnset = null;
      const digits = [];
      for (let k = 1; k <= trial.points; ++k) digits.push(String(k));
      const listenerStart = now();
      const keys = api.getKeyboardResponse({
        callback_function: (info) => onKey(info.key, listenerStart + info.rt),
        valid_responses: "ALL_KEYS", rt_method: "performance", persist: true, allow_held_key: false,
      });

      // Frame timing during playback: every animation frame from the first frame of the first
      // play to the end of the last.
      const frameTimes = [];
      let rafId = null;
      const tick = (t) => {
        frameTimes.push(t);
        rafId = requestAnimationFrame(tick);
      };

      const end = () => {
        api.cancelKeyboardResponse(keys);
        if (rafId !== null) cancelAnimationFrame(rafId);
        video.pause();
        video.removeAttribute("src");
        video.load();
        this.jsPsych.finishTrial(data);
      };

      const answer = (k, device, key, t) => {
        data.rating = k;
        data.response_device = device;
        data.response_key = key;
        data.response_time_ms = round(t - scaleOnset, 1);
        data.response_s = round(t / 1000, 4);
        data.wall_time = new Date().toISOString();
        end();
      };
      const choose = (k, device, key, t) => {
        if (!trial.confirm) return answer(k, device, key, t);
        if (selected === k && device === "mouse") return answer(k, device, key, t);
        selected = k;
        drawScale();
      };
      function onKey(key, t) {
        if (phase === "scale") {
          if (digits.includes(key)) choose(Number(key), "key", key, t);
          else if (trial.confirm && selected !== null && key === "Enter") answer(selected, "key", key, t);
        } else if (digits.includes(key)) {
          ++data.early_keys;
        }
      }

      function drawScale() {
        const l = scaleLayout(W, H, trial.points);
        const line = Math.max(2, l.box / 24);
        let html = `<div class="natlab-question" style="top:${Math.round(H * 0.22)}px;font-size:${Math.floor(H / 24)}px">${esc(trial.question)}</div>`;
        for (let k = 1; k <= trial.points; ++k) {
          const on = selected === k;
          html +=
            `<div class="natlab-box${on ? " natlab-selected" : ""}" data-rating="${k}" style="left:${l.x(k)}px;top:${l.top}px;` +
            `width:${l.box}px;height:${l.box}px;border:${line}px solid ${esc(trial.foreground)};` +
            `font-size:${Math.floor(l.box * 0.5)}px;line-height:${l.box}px;` +
            (on ? `background:${esc(trial.foreground)};color:${esc(trial.background)}` : "") + `">${k}</div>`;
        }
        const labelPx = Math.floor(H / 36), labelTop = Math.round(l.top + l.box * 1.25);
        html += `<div class="natlab-label" style="left:${l.x(1) + l.box / 2}px;top:${labelTop}px;font-size:${labelPx}px">${esc(trial.low_label)}</div>`;
        html += `<div class="natlab-label" style="left:${l.x(trial.points) + l.box / 2}px;top:${labelTop}px;font-size:${labelPx}px">${esc(trial.high_label)}</div>`;
        const hint = trial.confirm && selected !== null ? "Press Enter to confirm, or choose again"
          : `Press a number key (1–${trial.points}) or click a box`;
        html += `<div class="natlab-hint" style="top:${Math.round(H * 0.78)}px;font-size:${Math.floor(H / 40)}px">${esc(hint)}</div>`;
        scale.innerHTML = html;
        for (const box of scale.querySelectorAll(".natlab-box"))
          box.addEventListener("click", (e) => {
            if (phase === "scale") choose(Number(box.dataset.rating), "mouse", "mouse", e.timeStamp || now());
          });
      }

      const showScale = () => {
        if (rafId !== null) cancelAnimationFrame(rafId);
        rafId = null;
        const intervals = [];
        for (let i = 1; i < frameTimes.length; ++i) intervals.push(frameTimes[i] - frameTimes[i - 1]);
        const med = median(intervals);
        data.frames_shown = frameTimes.length;
        data.median_frame_interval_ms = round(med, 2);
        data.max_frame_interval_ms = intervals.length ? round(Math.max(...intervals), 2) : null;
        // As in the lab app, an interval over 1.5 refresh periods is a dropped frame; the refresh
        // period is not known in a browser, so the median interval stands for it.
        data.frames_dropped = med === null ? 0 : intervals.filter((d) => d > 1.5 * med).length;
        if (frameTimes.length) data.play_duration_ms = round(frameTimes[frameTimes.length - 1] - frameTimes[0], 1);
        if (video.getVideoPlaybackQuality) {
          const q = video.getVideoPlaybackQuality();
          data.video_frames = q.totalVideoFrames;
          data.video_frames_dropped = q.droppedVideoFrames;
        }
        video.style.display = "none";
        drawScale();
        scale.style.display = "block";
        phase = "scale";
        requestAnimationFrame((t) => {
          scaleOnset = t;  // the first frame that shows the scale
          data.scale_onset_s = round(t / 1000, 4);
          if (sim) sim.onScale(scale);
        });
      };

      const startVideo = () => {
        phase = "video";
        video.style.display = "block";
        if (sim) sim.onVideo();
        let first = true;
        video.addEventListener("playing", () => {
          if (!first) return;
          first = false;
          requestAnimationFrame((t) => {
            data.stimulus_onset_s = round(t / 1000, 4);
            frameTimes.push(t);
            rafId = requestAnimationFrame(tick);
          });
        });
        video.addEventListener("ended", () => {
          data.plays += 1;
          if (data.plays < trial.plays) {
            video.currentTime = 0;
            play();
          } else {
            showScale();
          }
        });
        play();
      };
      const play = () => {
        const p = video.play();
        if (p && p.catch)
          p.catch((err) => {
            // A browser that refuses to start the video (autoplay blocked): one click starts it.
            if (phase !== "video") return;
            const b = document.createElement("button");
            b.className = "jspsych-btn natlab-play";
            b.textContent = "Click to play the video";
            b.onclick = () => {
              b.remove();
              video.play();
            };
            stage.appendChild(b);
            console.warn("natlab: video.play() refused:", err);
          });
      };

      on_load && on_load();
      const startFixation = () => {
        if (trial.fixation_ms > 0) {
          fixation.style.display = "block";
          api.setTimeout(() => {
            fixation.style.display = "none";
            startVideo();
          }, trial.fixation_ms);
        } else {
          startVideo();
        }
      };
      if (trial.inter_trial_interval_ms > 0) api.setTimeout(startFixation, trial.inter_trial_interval_ms);
      else startFixation();
    }

    // jsPsych.simulate: "visual" runs the real trial (the video really plays) and answers like a
    // participant, by key or by a click on a box, with the odd early key; "data-only" makes up a
    // row. Ratings follow the lab app's simulated participant (Gen lower than Orig and Bln): they
    // exercise the software, they are not data.
    simulate(trial, simulation_mode, simulation_options, load_callback) {
      const r = this.jsPsych.randomization;
      const mean = trial.category === "Gen" ? 2.3 : 3.6;
      const rating = Math.min(trial.points, Math.max(1, Math.round(mean + r.sampleNormal(0, 0.9))));
      const defaults = {
        rating, response_device: Math.random() < 0.5 ? "key" : "mouse",
        response_time_ms: r.sampleExGaussian(700, 120, 1 / 300, true),
      };
      const want = this.jsPsych.pluginAPI.mergeSimulationData(defaults, simulation_options);
      if (simulation_mode === "data-only") {
        load_callback();
        this.jsPsych.finishTrial({
          stimulus: trial.stimulus, category: trial.category, trial: trial.trial, block: trial.block,
          repetition: trial.repetition, phase: trial.phase, rating: want.rating, response_time_ms: want.response_time_ms,
          response_device: want.response_device, response_key: want.response_device === "key" ? String(want.rating) : "mouse",
          early_keys: 0, plays: trial.plays,
        });
        return;
      }
      const api = this.jsPsych.pluginAPI;
      const sim = {
        onVideo: () => {
          if (Math.random() < 0.1) api.pressKey(String(1 + Math.floor(Math.random() * trial.points)), 50);
        },
        onScale: (scale) => {
          // A test may hold a trial on its rating screen (to take a screenshot): natlab-study.js's sim_hold.
          const hold = window.natlabSimHold ? window.natlabSimHold(trial) : null;
          if (hold) hold.then(() => respond(scale));
          else respond(scale);
        },
      };
      const respond = (scale) => {
        const delay = Math.max(50, Math.round(want.response_time_ms));
        if (want.response_device === "key") {
          api.pressKey(String(want.rating), delay);
          if (trial.confirm) api.pressKey("Enter", delay + 200);
        } else {
          const box = () => scale.querySelector(`.natlab-box[data-rating="${want.rating}"]`);
          api.setTimeout(() => {
            api.clickTarget(box());
            if (trial.confirm) api.setTimeout(() => api.clickTarget(box()), 200);
          }, delay);
        }
      };
      this.trial(this.jsPsych.getDisplayElement(), trial, load_callback, sim);
    }
  }
  NatlabRatingPlugin.info = info;
  return NatlabRatingPlugin;
})(jsPsychModule);
