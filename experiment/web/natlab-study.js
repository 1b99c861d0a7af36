// The online version of a natlab study (written by `natlab export web`, docs/online-study.md):
// the session of the lab app (docs/study-app.md) as a jsPsych 8 timeline. study-config.js holds
// the protocol's session design and the stimulus list; the URL names the participant.
//
// URL parameters: participant (or Prolific's PROLIFIC_PID; STUDY_ID and SESSION_ID are recorded),
// seed (replaces the protocol's [session] seed), session (the session number, default 1),
// data_format (json or csv: what is sent to save_url or offered for download; default json),
// simulate (visual or data-only: jsPsych's simulation mode, a scripted participant) and
// sim_rate (the simulation's video playback rate, default 1).
(function () {
  "use strict";
  const config = window.NATLAB_STUDY;
  const params = new URLSearchParams(window.location.search);
  const S = config.session;

  function esc(s) {
    return String(s).replace(/[&<>"']/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" })[c]);
  }
  // A text page as the lab app draws it: the protocol's text, line breaks kept.
  function page(text) {
    return `<div class="natlab-page" style="color:${esc(config.render.figure)}">${esc(text).replace(/\n/g, "<br>")}</div>`;
  }
  function showMessage(text) {
    document.body.innerHTML = `<div class="natlab-stage" style="background:${esc(config.render.background)}">${page(text)}</div>`;
  }
  function stop(text) {
    // Before jsPsych runs: the page says what is wrong and nothing else happens.
    showMessage(text);
    throw new Error("natlab: " + text);
  }

  function start(jatosParams) {
    const q = (name) => params.get(name) ?? (jatosParams ? jatosParams[name] : undefined) ?? null;
    let participant = q("participant") || q("PROLIFIC_PID");
    if (!participant && window.jatos && jatos.workerId) participant = "jatos" + jatos.workerId;
    if (!participant) participant = "web" + Math.random().toString(36).slice(2, 12);
    if (!/^[A-Za-z0-9_-]{1,64}$/.test(participant))
      stop("This link's participant ID is not valid (letters, digits, - and _ only, at most 64). Please check the link you were given.");
    const seedText = q("seed");
    if (seedText !== null && !/^[0-9]{1,20}$/.test(seedText)) stop("This link's seed '" + seedText + "' is not a whole number.");
    const protocolSeed = seedText !== null ? BigInt(seedText) : BigInt(S.seed);
    const sessionText = q("session");
    if (sessionText !== null && !/^[1-9][0-9]{0,3}$/.test(sessionText)) stop("This link's session '" + sessionText + "' is not a session number.");
    const session = sessionText !== null ? Number(sessionText) : 1;
    const dataFormat = q("data_format") || "json";
    if (dataFormat !== "json" && dataFormat !== "csv") stop("data_format must be json or csv, not '" + dataFormat + "'.");
    const simulate = q("simulate");
    const simRate = Number(q("sim_rate") || 1);
    if (!(simRate > 0 && simRate <= 16)) stop("sim_rate must be a number in (0, 16].");
    const simRt = q("sim_rt");  // the simulated participant's response time, ms (default: ex-Gaussian, ~1 s)
    if (q("sim_hold") === "1") {
      // Tests: the simulated participant waits on the first main trial's rating screen until
      // window.natlabRelease() is called (window.natlabHeld says it is there).
      window.natlabSimHold = (t) =>
        t.phase === "main" && t.trial === 1 ? new Promise((resolve) => { window.natlabHeld = true; window.natlabRelease = resolve; }) : null;
    }

    const scheduleSeed = natlabSchedule.participantSeed(protocolSeed, participant, session);
    const schedule = natlabSchedule.makeSchedule(
      { stimuli: config.stimuli.length, repetitions: S.repetitions, practice_trials: S.practice_trials, break_every: S.break_every },
      scheduleSeed);

    let saved = false, completed = false;
    const jsPsych = initJsPsych({
      // A study stopped before its trials (a browser that cannot play the videos) keeps its
      // message on the page: no end screen, no saving, no redirect to the completion URL.
      on_finish: () => {
        if (completed) endScreen();
        else document.documentElement.setAttribute("data-natlab-finished", "stopped");
      },
    });
    jsPsych.data.addProperties({
      participant, session, source: "online", protocol: config.protocol, schedule_seed: scheduleSeed.toString(),
      protocol_seed: protocolSeed.toString(), prolific_pid: q("PROLIFIC_PID"), study_id: q("STUDY_ID"),
      prolific_session_id: q("SESSION_ID"), screen_width: window.screen.width, screen_height: window.screen.height,
      device_pixel_ratio: window.devicePixelRatio, user_agent: navigator.userAgent, natlab_version: config.natlab_version,
      target: config.target,
    });

    const timeline = [];
    // 1. A browser that cannot play the videos stops here, before any trial.
    timeline.push({
      type: jsPsychCallFunction,
      func: () => {
        const v = document.createElement("video");
        const type = `video/mp4; codecs="${config.video_codec}"`;
        if (!v.canPlayType || v.canPlayType(type) === "")
          jsPsych.abortExperiment(page("This browser cannot play the study's videos (H.264 MP4, " + config.video_codec +
            ").\n\nPlease open the link again in a current version of Chrome, Edge, Firefox or Safari."));
      },
      data: { natlab_step: "codec-check" },
    });
    // 2. Every video is loaded before the first trial, with a progress bar.
    timeline.push({
      type: jsPsychPreload,
      video: config.stimuli.map((s) => s.video),
      auto_preload: false,
      show_progress_bar: true,
      message: page("Loading the videos of the study…"),
      error_message: page("The study's videos could not be loaded.\n\nPlease check your internet connection and open the link again."),
      continue_after_error: false,
      show_detailed_errors: true,
      data: { natlab_step: "preload" },
    });
    // 3. ...and each one opens and its first frame decodes.
    timeline.push({
      type: jsPsychCallFunction,
      async: true,
      func: (done) => {
        const check = (i) => {
          if (i >= config.stimuli.length) return done({ videos_checked: i });
          const s = config.stimuli[i];
          const v = document.createElement("video");
          v.muted = true;
          v.preload = "auto";
          let settled = false;
          const fail = (why) => {
            if (settled) return;
            settled = true;
            jsPsych.abortExperiment(page("This browser cannot play the study's videos (" + why + ").\n\n" +
              "Please open the link again in a current version of Chrome, Edge, Firefox or Safari."), { failed_video: s.video });
          };
          const timer = setTimeout(() => fail("no picture after 15 s"), 15000);
          v.onerror = () => { clearTimeout(timer); fail("error " + (v.error ? v.error.code : "?") + " decoding " + s.video); };
          v.onloadeddata = () => {
            if (settled) return;
            settled = true;
            clearTimeout(timer);
            v.removeAttribute("src");
            v.load();
            check(i + 1);
          };
          v.src = jsPsych.pluginAPI.getVideoBuffer(s.video) || s.video;
        };
        check(0);
      },
      data: { natlab_step: "video-check" },
    });

    const key_page = (text, step) => ({
      type: jsPsychHtmlKeyboardResponse, stimulus: page(text), choices: [" "], data: { natlab_step: step },
    });
    for (const text of S.instructions) timeline.push(key_page(text, "instructions"));

    const ratingTrial = (t, phase) => {
      const s = config.stimuli[t.stimulus];
      return {
        type: jsPsychNatlabRating, video: s.video, stimulus: s.id, category: s.category, trial: t.number, block: t.block,
        repetition: t.repetition, phase, plays: S.plays_per_trial, inter_trial_interval_ms: S.inter_trial_interval_ms,
        fixation_ms: S.fixation_ms, points: S.scale.points, question: S.scale.question, low_label: S.scale.low_label,
        high_label: S.scale.high_label, confirm: S.confirm_response, background: config.render.background,
        foreground: config.render.figure, playback_rate: simulate ? simRate : 1,
      };
    };
    for (const t of schedule.practice) timeline.push(ratingTrial(t, "practice"));
    if (schedule.practice.length) timeline.push(key_page("The practice is over; the study begins now.\n\nPress SPACE to start.", "practice-end"));
    const total = schedule.trials.length;
    for (const t of schedule.trials) {
      timeline.push(ratingTrial(t, "main"));
      if (natlabSchedule.breakAfter(t.number, total, S.break_every))
        timeline.push(key_page("Time for a short break.\n\n" + t.number + " of " + total +
          " done.\n\nPress SPACE when you are ready to go on.", "break"));
    }

    // Saving: JATOS (jatos.js), the protocol's save_url, or a download at the end.
    const dataText = () => (dataFormat === "csv" ? jsPsych.data.get().csv() : jsPsych.data.get().json());
    const fileName = `natlab-${config.protocol}-${participant}-session${session}.${dataFormat}`;
    timeline.push({
      type: jsPsychCallFunction,
      async: true,
      func: (done) => {
        completed = true;
        jsPsych.getDisplayElement().innerHTML = page("Saving your answers…");
        const text = dataText();
        if (config.target === "jatos") {
          jatos.submitResultData(text).then(() => { saved = true; done({ saved: "jatos" }); }, () => done({ saved: false }));
        } else if (config.save_url) {
          const send = (attempt) =>
            fetch(config.save_url, {
              method: "POST", body: text, keepalive: text.length < 60000,
              headers: { "Content-Type": dataFormat === "csv" ? "text/csv" : "application/json", "X-Natlab-File": fileName },
            }).then((r) => {
              if (!r.ok) throw new Error("HTTP " + r.status);
              saved = true;
              done({ saved: config.save_url });
            }).catch((e) => {
              console.warn("natlab: saving failed:", e);
              if (attempt < 3) setTimeout(() => send(attempt + 1), 1000 * attempt);
              else done({ saved: false });
            });
          send(1);
        } else {
          done({ saved: "download" });
        }
      },
      data: { natlab_step: "save" },
    });

    function endScreen() {
      const el = jsPsych.getDisplayElement();
      let text = "Thank you!\n\nThe session is complete.";
      const redirect = config.completion_url;
      if (!saved && config.target !== "jatos" && config.save_url) text += "\n\nYour answers could not be sent. Please download them and send the file to the researchers.";
      if (redirect && (saved || !config.save_url)) text += "\n\nYou will now be taken back to complete the study.";
      el.innerHTML = page(text);
      document.documentElement.setAttribute("data-natlab-finished", saved ? "saved" : "not-saved");
      if (!saved && config.target !== "jatos") {
        const b = document.createElement("button");
        b.className = "jspsych-btn natlab-download";
        b.textContent = "Download your answers";
        b.onclick = () => jsPsych.data.get().localSave(dataFormat, fileName);
        el.querySelector(".natlab-page").appendChild(document.createElement("br"));
        el.querySelector(".natlab-page").appendChild(b);
      }
      if (config.target === "jatos") {
        // A simulated participant ends its JATOS study run but is not sent to the completion URL.
        if (simulate) setTimeout(() => jatos.endStudy(saved), 500);
        else setTimeout(() => (redirect ? jatos.endStudyAndRedirect(redirect, saved) : jatos.endStudy(saved)), 3000);
      } else if (redirect && (saved || !config.save_url) && !simulate) {
        setTimeout(() => window.location.assign(redirect), 3000);
      }
    }

    window.natlabRun = { jsPsych, schedule, participant, session, scheduleSeed: scheduleSeed.toString() };
    if (simulate) {
      if (simulate !== "visual" && simulate !== "data-only") stop("simulate must be visual or data-only, not '" + simulate + "'.");
      jsPsych.simulate(timeline, simulate, simRt ? { default: { data: { response_time_ms: Number(simRt) } } } : {});
    } else {
      jsPsych.run(timeline);
    }
  }

  if (config.target === "jatos") {
    if (!window.jatos) stop("This is the JATOS version of the study: import the .jzip into JATOS and start it from there.");
    jatos.onLoad(() => start(jatos.urlQueryParameters || {}));
  } else {
    start(null);
  }
})();
