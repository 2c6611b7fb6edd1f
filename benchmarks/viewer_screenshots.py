"""Open recordings in the real Rerun web viewer in headless Chromium and save what a user sees, as PNGs.

    apt-get install -y chromium                      # once (Debian); pip install websockets (the bench extra)
    MUJOCO_GL=egl python benchmarks/viewer_screenshots.py RUN_DIR_OR_RRD [...] --out docs/images [--wait 75]
        [--timeline step] [--names skills-run,eval]

Each recording is served by ``rerun --web-viewer`` on 127.0.0.1 (nothing listens elsewhere), loaded by Chromium
with a software GPU (SwiftShader: the viewer falls back to WebGL and shows a banner saying so), given ``--wait``
seconds of real time (the wasm viewer does not render in virtual time), and captured over the DevTools protocol.
Run it by hand or from a benchmark, not in CI: it needs Chromium and takes about a minute a recording.
"""

from __future__ import annotations

import argparse
import asyncio
import base64
import contextlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.parse
import urllib.request
from pathlib import Path

BROWSERS = ("chromium", "chromium-browser", "google-chrome")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def wait_for(url: str, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        try:
            with urllib.request.urlopen(url, timeout=2):
                return
        except OSError:
            time.sleep(0.5)
    raise SystemExit(f"{url} did not answer within {seconds:.0f} s")


def page_socket(debug_port: int) -> str:
    with urllib.request.urlopen(f"http://127.0.0.1:{debug_port}/json") as response:
        pages = [p for p in json.load(response) if p.get("type") == "page"]
    return pages[0]["webSocketDebuggerUrl"]


async def capture(socket_url: str, out: Path, width: int, height: int, wait: float) -> None:
    """Pin the page's viewport to width x height (a headless window's is smaller), give the viewer ``wait``
    seconds, then capture it."""
    import websockets

    async with websockets.connect(socket_url, max_size=2**27) as ws:
        async def call(ident: int, method: str, params: dict) -> dict:
            await ws.send(json.dumps({"id": ident, "method": method, "params": params}))
            while True:
                reply = json.loads(await ws.recv())
                if reply.get("id") == ident:
                    return reply

        await call(1, "Emulation.setDeviceMetricsOverride",
                   {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False})
        await asyncio.sleep(wait)
        reply = await call(2, "Page.captureScreenshot", {"format": "png"})
        out.write_bytes(base64.b64decode(reply["result"]["data"]))


def screenshot(recording: Path, out: Path, wait: float, width: int, height: int) -> None:
    browser = next((shutil.which(b) for b in BROWSERS if shutil.which(b)), None)
    if browser is None:
        raise SystemExit("no Chromium found: apt-get install -y chromium")
    rerun = Path(sys.executable).with_name("rerun")
    web_port, grpc_port, debug_port = free_port(), free_port(), free_port()
    server = subprocess.Popen([str(rerun), "--web-viewer", "--bind", "127.0.0.1", "--web-viewer-port", str(web_port),
                               "--port", str(grpc_port), "-j", "1", str(recording)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    profile = tempfile.mkdtemp(prefix="viewer-shot-")
    chrome = None
    try:
        wait_for(f"http://127.0.0.1:{web_port}/", 60)
        source = urllib.parse.quote(f"rerun+http://127.0.0.1:{grpc_port}/proxy", safe="")
        page = f"http://127.0.0.1:{web_port}/?url={source}"
        chrome = subprocess.Popen([browser, "--headless=new", "--no-sandbox", "--use-gl=angle",
                                   "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                                   f"--window-size={width},{height}", f"--remote-debugging-port={debug_port}",
                                   f"--user-data-dir={profile}", page],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        wait_for(f"http://127.0.0.1:{debug_port}/json/version", 30)
        asyncio.run(capture(page_socket(debug_port), out, width, height, wait))
    finally:
        for process in (chrome, server):  # each in its own session: its children (rerun's viewer binary, the
            if process is not None:       # browser's renderers) go with it
                stop_group(process)
        shutil.rmtree(profile, ignore_errors=True)


def stop_group(process: subprocess.Popen) -> None:
    try:
        os.killpg(process.pid, signal.SIGTERM)
        process.wait(10)
    except (ProcessLookupError, subprocess.TimeoutExpired):
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("recordings", nargs="+", type=Path, help="run directories or .rrd files")
    parser.add_argument("--out", type=Path, default=Path("docs/images"))
    parser.add_argument("--names", default="", help="comma-separated PNG names (default: the run directory's)")
    parser.add_argument("--wait", type=float, default=75.0, help="seconds the viewer gets to load and draw")
    parser.add_argument("--size", default="1600x1000")
    args = parser.parse_args()
    width, height = (int(v) for v in args.size.split("x"))
    names = [n for n in args.names.split(",") if n] or [None] * len(args.recordings)
    args.out.mkdir(parents=True, exist_ok=True)
    for recording, name in zip(args.recordings, names, strict=True):
        path = recording / "trace.rrd" if recording.is_dir() else recording
        target = args.out / f"{name or path.parent.parent.name + '-' + path.parent.name}.png"
        screenshot(path, target, args.wait, width, height)
        print(target, flush=True)


if __name__ == "__main__":
    main()
