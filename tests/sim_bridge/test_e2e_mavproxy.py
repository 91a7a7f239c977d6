"""MAVProxy, the ground station our users run, against a real bridge process.

Scripted through its stdin: connect, list the mission, fetch the parameters (FTP first,
then the fallback at once), roll right with an RC override, and check the link counts
no loss and prints no warnings.
"""

import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
from bridge_fixture import running_bridge

pytest.importorskip("MAVProxy")
pytestmark = pytest.mark.slow


def _mavproxy(port: int, script: list[tuple[float, str]]) -> str:
    exe = str(Path(sys.executable).with_name("mavproxy.py"))
    if not Path(exe).is_file():
        exe = shutil.which("mavproxy.py") or pytest.skip("mavproxy.py is not installed")
    proc = subprocess.Popen(
        [exe, f"--master=udpout:127.0.0.1:{port}", "--default-modules=wp,param,rc,ftp,fence,link",
         "--state-basedir", "/tmp"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    try:
        for delay_s, line in script:
            time.sleep(delay_s)
            proc.stdin.write(line + "\n")
            proc.stdin.flush()
        proc.stdin.close()  # end of input: MAVProxy unloads its modules and exits
        proc.wait(timeout=30)
        out = proc.stdout.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return out


def test_mavproxy_lists_fetches_rolls_and_sees_a_clean_link(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MAVProxy writes mav.tlog, way.txt, mav.parm here
    with running_bridge("--clock", "realtime", "--mission", "configs/tracks/task1.yaml") as (
        _,
        port,
    ):
        out = _mavproxy(port, [
            (6.0, "wp list"), (3.0, "param fetch"), (6.0, "rc 1 1800"),
            (1.0, "status ATTITUDE"), (0.5, "link"), (1.0, ""),
        ])  # fmt: skip
    assert "Detected vehicle 1:1" in out, out
    assert re.search(r"Saved 7 waypoints", out), out  # 5 legs + home + DO_JUMP
    assert re.search(r"Received \d+ parameters", out) and "Requested parameter list" in out, out
    assert "timed out" not in out, out  # FTP answered at once, then the fallback
    att = re.findall(r"ATTITUDE \{.*?rollspeed : (-?[\d.e-]+)", out)
    assert att and float(att[-1]) > 0.3, out  # ch1 high rolls right (positive roll rate)
    link = re.search(r"link 1 OK \((\d+) packets.*?(\d+) lost, ([\d.]+)% loss", out)
    assert link and int(link.group(2)) == 0 and float(link.group(3)) == 0.0, out
    for warning in ("fence breach", "rejected", "Fence", "FAILED"):
        assert warning not in out, (warning, out)
