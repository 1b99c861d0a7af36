// A stand-in for JATOS's jatos.js in the web tests (tests/web/run_browser.py --jatos-stub): the
// part of its API that natlab-study.js uses. Result data goes to the test server's /save, and the
// end of the study is marked on the page (data-jatos-ended) instead of leaving it.
window.jatos = {
  workerId: 42,
  urlQueryParameters: Object.fromEntries(new URLSearchParams(window.location.search)),
  onLoad(callback) {
    setTimeout(callback, 0);
  },
  submitResultData(data) {
    const name = "jatos-" + (this.urlQueryParameters.participant || this.urlQueryParameters.PROLIFIC_PID || "worker") + ".json";
    return fetch("/save", { method: "POST", body: data, headers: { "X-Natlab-File": name } }).then((r) => {
      if (!r.ok) throw new Error("HTTP " + r.status);
    });
  },
  endStudy(successful) {
    document.documentElement.setAttribute("data-jatos-ended", "endStudy " + successful);
  },
  endStudyAndRedirect(url, successful) {
    document.documentElement.setAttribute("data-jatos-ended", "endStudyAndRedirect " + url + " " + successful);
  },
};
