"""`urplan ur sim` against a third-party UR client: SDU's ur_rtde (PyPI
`ur-rtde`), its dashboard client, RTDE receive interface and RTDE I/O
interface, unchanged.

ur_rtde's RTDE interfaces always use port 30004, so the sim binds the
robot's real ports on 127.0.0.1 (the dashboard gets an ephemeral one). The
test is skipped, saying why, when ur_rtde has no wheel for this Python or
port 30004 is taken.
"""

import json
import socket
import subprocess
import time

import pytest

ur_rtde = pytest.importorskip("rtde_receive", reason="ur_rtde (PyPI ur-rtde) is not installed")
import dashboard_client  # noqa: E402  (same wheel)
import rtde_io  # noqa: E402


def _port_free(port):
    with socket.socket() as s:
        try:
            s.bind(("127.0.0.1", port))
            return True
        except OSError:
            return False


@pytest.fixture
def sim(cli):
    if not _port_free(30004):
        pytest.skip("port 30004 is taken; ur_rtde's RTDE interfaces use no other")
    p = subprocess.Popen(
        [str(cli.path), "ur", "sim", "--rate", "500", "--power-off",
         "--dashboard-port", "0", "--primary-port", "0", "--secondary-port", "0"],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
    )
    try:
        ports = json.loads(p.stdout.readline())
        yield ports
    finally:
        p.kill()
        p.wait()


def test_ur_rtde_dashboard_receive_and_io_work_unchanged(sim):
    d = dashboard_client.DashboardClient("127.0.0.1", sim["dashboard_port"])
    d.connect()
    assert d.polyscopeVersion() == "5.11.1.108318"  # ur_rtde parses "URSoftware 5.11.1.108318 (…)"
    assert d.robotmode() == "Robotmode: POWER_OFF"
    d.powerOn()
    d.brakeRelease()
    deadline = time.time() + 5
    while d.robotmode() != "Robotmode: RUNNING":
        assert time.time() < deadline, d.robotmode()
        time.sleep(0.1)
    assert d.safetystatus() == "Safetystatus: NORMAL"
    assert d.isInRemoteControl()

    # ur_rtde asks for its whole default output list (and a trailing comma).
    r = ur_rtde.RTDEReceiveInterface("127.0.0.1", 500.0)
    assert r.getRobotMode() == 7
    assert r.getSafetyMode() == 1
    q = r.getActualQ()
    assert len(q) == 6 and abs(q[0] - 0.61011434) < 1e-6
    assert len(r.getActualTCPPose()) == 6

    io = rtde_io.RTDEIOInterface("127.0.0.1")
    assert io.setSpeedSlider(0.4)
    assert io.setStandardDigitalOut(3, True)
    assert io.setInputIntRegister(18, 77)
    deadline = time.time() + 2
    while r.getSpeedScaling() != pytest.approx(0.4) or r.getActualDigitalOutputBits() != 8:
        assert time.time() < deadline, (r.getSpeedScaling(), r.getActualDigitalOutputBits())
        time.sleep(0.02)
    io.disconnect()
    r.disconnect()
    d.powerOff()
    assert d.robotmode() == "Robotmode: POWER_OFF"
    d.disconnect()
