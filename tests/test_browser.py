"""A real browser runs the course: JupyterLab, headless Chromium, notebooks 01, 03 and 04 and their widgets.

Each test starts from a temporary copy of ``notebooks/`` (the committed notebooks are never
touched), opens one notebook in JupyterLab, runs all its cells from the Run menu, waits until
every code cell has an execution count and the kernel is idle, then moves one control of the
notebook's widget and checks that the plot the widget drives is redrawn in place: its <img>
changes and the widget's cell shows exactly one image. No output may hold a traceback.
A screenshot of each notebook goes to ``test-artifacts/`` (or ``$ICUBWORDS_TEST_ARTIFACTS``).

Needs Debian's ``chromium`` and ``chromium-driver`` (or ``$ICUBWORDS_CHROMIUM`` and
``$ICUBWORDS_CHROMEDRIVER``) and the Python package ``selenium``; skips without them. The
driver is always the given file, so Selenium Manager never downloads anything. Deselect with
``-m "not browser"``.
"""

from __future__ import annotations

import ctypes
import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from dataclasses import dataclass
from pathlib import Path

import psutil
import pytest

pytestmark = pytest.mark.browser

REPO = Path(__file__).resolve().parents[1]

#: Folder of the screenshots (default: ``test-artifacts/`` at the repository's root).
ARTIFACTS_ENV = "ICUBWORDS_TEST_ARTIFACTS"
#: The browser and its driver (default: ``chromium`` and ``chromedriver`` on the PATH).
CHROMIUM_ENV = "ICUBWORDS_CHROMIUM"
CHROMEDRIVER_ENV = "ICUBWORDS_CHROMEDRIVER"

#: Seconds allowed for "Run All Cells" of one notebook (notebook 01 records trials with pictures:
#: about 2 minutes here).
RUN_ALL_TIMEOUT = 600.0
#: Seconds allowed for one widget change to redraw its plot (a new trial in notebook 01's explorer).
REDRAW_TIMEOUT = 300.0


@dataclass(frozen=True)
class WidgetCase:
    notebook: str
    marker: str  #: text of the widget cell's source that identifies it
    control: str  #: the description of the dropdown to change
    value: str  #: the option to pick


CASES = [
    WidgetCase("01_recording.ipynb", "course.make_explorer()", "object", "box"),
    WidgetCase("03_open_loop_tests.ipynb", "course.make_open_loop_widget(", "object", "box"),
    # notebook 04's demonstration: the cue-conflict test, the roundness input swapped for the twin's
    WidgetCase(
        "04_what_the_words_mean.ipynb",
        "course.make_cue_conflict_widget(",
        "roundness reads",
        "the twin's look",
    ),
]


def _executable(env: str, name: str) -> str | None:
    path = os.environ.get(env) or shutil.which(name) or f"/usr/bin/{name}"
    return path if Path(path).is_file() and os.access(path, os.X_OK) else None


def _end_with_parent() -> None:
    """In the server's process before it starts (Linux): the kernel sends it SIGTERM if pytest dies."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM, 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _children() -> set[int]:
    return {p.pid for p in psutil.Process().children(recursive=True)}


def _tree(pid: int) -> list[psutil.Process]:
    """A process and all its descendants (empty if it has ended)."""
    try:
        root = psutil.Process(pid)
        return [root, *root.children(recursive=True)]
    except psutil.NoSuchProcess:
        return []


def _running(p: psutil.Process) -> bool:
    try:
        return p.is_running() and p.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def _wait_ended(procs: list[psutil.Process], timeout: float) -> list[psutil.Process]:
    """Wait up to ``timeout`` s for the processes to end; return those still running."""
    deadline = time.monotonic() + timeout
    while (alive := [p for p in procs if _running(p)]) and time.monotonic() < deadline:
        time.sleep(0.2)
    return alive


def _stop(procs: list[psutil.Process], grace: float = 15.0) -> list[psutil.Process]:
    """Wait ``grace`` s for the processes to end, then terminate (and kill) those still running.

    Returns the ones that had to be stopped: they outlived the orderly shutdown.
    """
    alive = _wait_ended(procs, grace)
    for signal_them in (psutil.Process.terminate, psutil.Process.kill):
        for p in _wait_ended(alive, 0):
            try:
                signal_them(p)
            except psutil.NoSuchProcess:
                pass
        _wait_ended(alive, 10)
    return alive


@dataclass
class Lab:
    url: str
    token: str
    root: Path
    log: Path

    def api(self, path: str, method: str = "GET") -> object:
        req = urllib.request.Request(f"{self.url}/api/{path}", method=method)
        req.add_header("Authorization", f"token {self.token}")
        with urllib.request.urlopen(req, timeout=10) as resp:
            body = resp.read()
        return json.loads(body) if body else None

    def kernels_idle(self) -> bool:
        kernels = self.api("kernels")
        return bool(kernels) and all(k["execution_state"] == "idle" for k in kernels)


@pytest.fixture(scope="module")
def browser_paths() -> tuple[str, str]:
    """(chromium, chromedriver); skip without them or without selenium."""
    pytest.importorskip("selenium", reason="the browser test needs the Python package selenium")
    chromium = _executable(CHROMIUM_ENV, "chromium")
    driver = _executable(CHROMEDRIVER_ENV, "chromedriver")
    if chromium is None or driver is None:
        pytest.skip(
            "the browser test needs chromium and chromedriver "
            "(Debian: apt-get install chromium chromium-driver)"
        )
    return chromium, driver


@pytest.fixture(scope="module")
def artifacts() -> Path:
    folder = Path(os.environ.get(ARTIFACTS_ENV) or REPO / "test-artifacts")
    folder.mkdir(parents=True, exist_ok=True)
    return folder


@pytest.fixture(scope="module")
def lab(browser_paths, tmp_path_factory):
    """JupyterLab on 127.0.0.1 with a token, serving a copy of notebooks/; stopped with its kernels."""
    tmp = tmp_path_factory.mktemp("lab")
    root = tmp / "notebooks"
    shutil.copytree(REPO / "notebooks", root, ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
    settings = tmp / "user-settings"
    for plugin, values in {
        # every cell in the page (no windowing), no news or update pop-ups
        "@jupyterlab/notebook-extension/tracker": {"windowingMode": "none"},
        "@jupyterlab/apputils-extension/notification": {"fetchNews": "false", "checkForUpdates": False},
    }.items():
        path = settings / f"{plugin}.jupyterlab-settings"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(values))
    env = dict(os.environ)
    # A user's JupyterLab: the kernel picks the inline backend itself (MPLBACKEND=Agg would show no plots).
    env.pop("MPLBACKEND", None)
    # The library of this clone, the results folder and cache as the notebooks' nbval runs see them
    # (ICUBWORDS_CACHE, ICUBWORDS_RESULTS are passed on as set); Jupyter's own folders are temporary.
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO), env.get("PYTHONPATH")) if p)
    for var, sub in (
        ("JUPYTER_CONFIG_DIR", "config"),
        ("JUPYTER_DATA_DIR", "data"),
        ("JUPYTER_RUNTIME_DIR", "runtime"),
        ("IPYTHONDIR", "ipython"),
    ):
        env[var] = str(tmp / sub)
    token = secrets.token_hex(16)
    port = _free_port()
    log = tmp / "jupyterlab.log"
    before = _children()
    with open(log, "wb") as out:
        server = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "jupyter",
                "lab",
                "--no-browser",
                "--ServerApp.ip=127.0.0.1",
                f"--ServerApp.port={port}",
                "--ServerApp.port_retries=0",
                f"--IdentityProvider.token={token}",
                f"--ServerApp.root_dir={root}",
                "--ServerApp.terminals_enabled=False",
                f"--LabApp.user_settings_dir={settings}",
                f"--LabApp.workspaces_dir={tmp / 'workspaces'}",
                "--LabApp.extension_manager=readonly",  # never asks PyPI
                "--LabApp.expose_app_in_browser=True",  # window.jupyterapp: the cells' models
                *(["--allow-root"] if hasattr(os, "geteuid") and os.geteuid() == 0 else []),
            ],
            cwd=root,
            env=env,
            stdout=out,
            stderr=subprocess.STDOUT,
            start_new_session=True,  # Ctrl-C goes to pytest, whose finalizer stops the server
            preexec_fn=_end_with_parent if sys.platform.startswith("linux") else None,
        )
    started = Lab(f"http://127.0.0.1:{port}", token, root, log)
    try:
        deadline = time.monotonic() + 120
        while True:
            if server.poll() is not None:
                pytest.fail(f"JupyterLab ended with status {server.returncode}:\n{log.read_text()[-3000:]}")
            try:
                started.api("status")
                break
            except (urllib.error.URLError, OSError):
                if time.monotonic() > deadline:
                    pytest.fail(f"JupyterLab did not answer in 120 s:\n{log.read_text()[-3000:]}")
                time.sleep(0.5)
        yield started
    finally:
        tree = _tree(server.pid)
        try:
            for kernel in started.api("kernels"):
                started.api(f"kernels/{kernel['id']}", method="DELETE")
        except (urllib.error.URLError, OSError):
            pass  # the server is gone already; its kernels are stopped below
        server.terminate()
        try:
            server.wait(timeout=30)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait(timeout=30)
        left = _stop(tree)
        others = [p for pid in _children() - before for p in _tree(pid)[:1] if _running(p)]
        assert not left, f"processes left by JupyterLab: {[p.pid for p in left]}"
        assert not others, f"processes left by the browser tests: {[p.pid for p in others]}"


@pytest.fixture
def driver(browser_paths, tmp_path):
    """Headless Chromium through the given chromedriver; quit (with chromedriver) afterwards."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    chromium, chromedriver = browser_paths
    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for arg in (
        "--headless=new",
        "--no-sandbox",  # chromium refuses to run as root with its sandbox
        "--disable-dev-shm-usage",
        "--disable-gpu",
        "--window-size=1400,1800",
        f"--user-data-dir={tmp_path / 'chromium-profile'}",
    ):
        options.add_argument(arg)
    service = Service(executable_path=chromedriver, log_output=str(tmp_path / "chromedriver.log"))
    browser = webdriver.Chrome(service=service, options=options)
    try:
        yield browser
    finally:
        tree = _tree(service.process.pid)
        try:
            browser.quit()
        finally:
            left = _stop(tree)
            assert not left, f"processes left by chromium or chromedriver: {[p.pid for p in left]}"


# ------------------------------------------------------------------ what the page shows (JavaScript)
# JupyterLab runs with expose_app_in_browser: window.jupyterapp is the application, and
# shell.currentWidget the notebook panel open in it (its cells' models hold what the page shows).
CELLS_JS = """
const panel = window.jupyterapp && window.jupyterapp.shell.currentWidget;
if (!panel || !panel.content || !panel.content.widgets || !panel.context) return null;
if (!panel.context.path.endsWith(arguments[0])) return null;
return panel.content.widgets.filter(c => c.model.type === 'code').map(c => ({
  count: c.model.executionCount,
  source: c.model.sharedModel.getSource(),
  outputs: c.model.outputs.toJSON(),
}));
"""

#: The widget's cell and its pictures, each as "length:FNV-1a hash" of its src (a data: URL).
WIDGET_CELL_JS = """
const print = src => {
  let h = 0x811c9dc5;
  for (let i = 0; i < src.length; i++) h = Math.imul(h ^ src.charCodeAt(i), 0x01000193) >>> 0;
  return `${src.length}:${h.toString(16)}`;
};
const panel = window.jupyterapp.shell.currentWidget;
const cell = panel.content.widgets.find(c => c.model.sharedModel.getSource().includes(arguments[0]));
if (!cell) return null;
const area = cell.node.querySelector('.jp-Cell-outputArea');
const widgetOut = area && area.querySelector('.widget-output');
return {
  node: cell.node,
  images: area ? [...area.querySelectorAll('img')].map(i => print(i.src)) : [],
  widgetImages: widgetOut ? [...widgetOut.querySelectorAll('img')].map(i => print(i.src)) : null,
};
"""

#: The text the widget's cell shows in its output area.
WIDGET_CELL_TEXT_JS = """
const panel = window.jupyterapp.shell.currentWidget;
const cell = panel.content.widgets.find(c => c.model.sharedModel.getSource().includes(arguments[0]));
const area = cell && cell.node.querySelector('.jp-Cell-outputArea');
return area ? area.innerText : null;
"""

#: Widgets that fail to render say so in the page, not in the cell's outputs.
WIDGET_ERRORS_JS = """
return [...document.querySelectorAll('.jp-OutputArea-output')].map(o => o.innerText || '').filter(
  t => /Error displaying widget|Error rendering|model not found/.test(t)).map(t => t.slice(0, 2000));
"""


def _errors(driver, notebook: str) -> list[str]:
    """Error outputs, tracebacks on stderr, and widgets that failed to render, in the open notebook."""
    found = list(driver.execute_script(WIDGET_ERRORS_JS))
    for cell in driver.execute_script(CELLS_JS, notebook) or []:
        for out in cell["outputs"]:
            text = out.get("text", "")
            text = "".join(text) if isinstance(text, list) else text
            if out.get("output_type") == "error":
                found.append(f"{cell['source'][:80]!r}: {out.get('ename')}: {out.get('evalue')}")
            elif out.get("name") == "stderr" and "Traceback" in text:
                found.append(f"{cell['source'][:80]!r}: {text[-2000:]}")
    return found


def _wait(what: str, condition, timeout: float, poll: float = 1.0, state=None):
    """Poll ``condition()`` until it is true and return it; fail after ``timeout`` s (with ``state()``)."""
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() > deadline:
            pytest.fail(
                f"timed out after {timeout:.0f} s waiting for {what}" + (f": {state()}" if state else "")
            )
        time.sleep(poll)


def _open_and_run_all(driver, lab: Lab, notebook: str, marker: str) -> None:
    """Open the notebook, check that its unrun widget cell (``marker``: text of its source) shows the
    committed picture of the widget's default view and not ``VBox(children=...``, clear the
    committed outputs, Run All Cells; wait until all ran, kernel idle."""
    # reset: a fresh workspace, so no other notebook is reopened (with a kernel of its own)
    driver.get(f"{lab.url}/lab/tree/{notebook}?reset&token={lab.token}")
    cells = lambda: driver.execute_script(CELLS_JS, notebook)  # noqa: E731
    _wait("the notebook's cells", cells, 120)
    _wait(
        "the notebook's kernel, the only one",
        lambda: [s["path"] for s in lab.api("sessions")] == [notebook] and lab.kernels_idle(),
        120,
        state=lambda: lab.api("sessions"),
    )
    unrun = _wait(
        "the unrun widget cell's picture",
        lambda: (v := driver.execute_script(WIDGET_CELL_JS, marker)) and v["images"] and v,
        60,
    )
    assert len(unrun["images"]) == 1, "the unrun widget cell shows more than one picture"
    shown = driver.execute_script(WIDGET_CELL_TEXT_JS, marker) or ""
    assert "children=" not in shown, f"the unrun widget cell shows the widget's text: {shown[:200]!r}"
    _menu(driver, "Edit", "Clear Outputs of All Cells")  # the committed outputs would pass as run
    _wait(
        "the outputs to be cleared",
        lambda: all(c["count"] is None and not c["outputs"] for c in cells()),
        30,
    )
    _menu(driver, "Run", "Run All Cells")

    def all_ran() -> bool:
        return all(c["count"] is not None for c in cells()) and lab.kernels_idle()

    def not_run() -> str:
        waiting = [repr(c["source"][:60]) for c in cells() if c["count"] is None]
        return f"kernels {lab.api('kernels')}; cells without a count: " + "; ".join(waiting)

    _wait(f"every cell of {notebook} to run", all_ran, RUN_ALL_TIMEOUT, poll=2.0, state=not_run)


def _menu(driver, menu: str, item: str) -> None:
    """Click ``menu`` in JupyterLab's menu bar, then its entry ``item`` (found by their labels)."""
    from selenium.webdriver.common.by import By

    def labelled(kind: str, label: str):
        return [
            e
            for e in driver.find_elements(By.CSS_SELECTOR, f".lm-{kind}-item")
            for name in e.find_elements(By.CSS_SELECTOR, f".lm-{kind}-itemLabel")
            if name.get_attribute("textContent").strip() == label
        ]

    _wait(f"the menu {menu}", lambda: labelled("MenuBar", menu), 60)[0].click()
    _wait(f"the menu item {menu} > {item}", lambda: labelled("Menu", item), 30)[0].click()


def _select(driver, case: WidgetCase) -> None:
    """Pick ``case.value`` in the widget's dropdown ``case.control``, as a user would."""
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    cell = driver.execute_script(WIDGET_CELL_JS, case.marker)["node"]
    for dropdown in cell.find_elements(By.CSS_SELECTOR, ".widget-dropdown"):
        if (
            dropdown.find_element(By.CSS_SELECTOR, "label").get_attribute("textContent").strip()
            == case.control
        ):
            select = dropdown.find_element(By.CSS_SELECTOR, "select")
            driver.execute_script("arguments[0].scrollIntoView({block: 'start'});", cell)
            Select(select).select_by_visible_text(case.value)
            return
    pytest.fail(f"no dropdown {case.control!r} in the widget of {case.notebook}")


@pytest.mark.parametrize("case", CASES, ids=[c.notebook.split("_")[0] for c in CASES])
def test_notebook_widget_in_browser(case, lab, driver, artifacts):
    from selenium.common.exceptions import WebDriverException

    shot = artifacts / f"{Path(case.notebook).stem}.png"
    try:
        _open_and_run_all(driver, lab, case.notebook, case.marker)
        assert _errors(driver, case.notebook) == []
        first = _wait(
            "the widget's plot",
            lambda: (v := driver.execute_script(WIDGET_CELL_JS, case.marker)) and v["widgetImages"] and v,
            60,
        )
        assert len(first["widgetImages"]) == 1, "the widget shows more than one plot"
        assert first["images"] == first["widgetImages"], "the widget's cell shows a plot outside the widget"

        _select(driver, case)

        def redrawn():
            view = driver.execute_script(WIDGET_CELL_JS, case.marker)
            changed = view["widgetImages"] and view["widgetImages"][-1] != first["widgetImages"][0]
            return view if changed and lab.kernels_idle() else None

        _wait(f"the plot to change after {case.control} = {case.value}", redrawn, REDRAW_TIMEOUT)
        time.sleep(2.0)  # a second picture, if any, would arrive now
        after = driver.execute_script(WIDGET_CELL_JS, case.marker)
        assert len(after["widgetImages"]) == 1, "the widget shows more than one plot after the change"
        assert after["images"] == after["widgetImages"], "a plot appears outside the widget after the change"
        assert after["widgetImages"][0] != first["widgetImages"][0]
        assert _errors(driver, case.notebook) == []
    finally:
        try:
            driver.save_screenshot(str(shot))
        except WebDriverException:
            pass  # the browser is gone: the test's own failure says why
        try:
            for session in lab.api("sessions"):  # free the kernel for the next notebook
                lab.api(f"sessions/{session['id']}", method="DELETE")
        except OSError:
            pass  # the server is gone: its fixture says why
