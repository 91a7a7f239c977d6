"""A person as the shadow pilot: MANUAL_CONTROL from a ground station the vehicle does not
obey (system 254) becomes the label of the frame during which it arrived."""

import numpy as np
import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as M

from common.errors import LogFormatError
from common.tlog import TlogWriter
from training.config import DatasetConfig, MirrorConfig, ResampleConfig
from training.dataset import build_dataset

PLAIN = dict(mirror=MirrorConfig(enabled=False), resample=ResampleConfig(enabled=False))


def test_manual_control_from_a_shadow_gcs_labels_frames(tmp_path, synth_log):
    src, _ = synth_log
    out = tmp_path / "person.tlog"
    gcs = M.MAVLink(None, srcSystem=254, srcComponent=190)
    conn = mavutil.mavlink_connection(str(src), dialect="ardupilotmega")
    sent, episode, last_ms = {}, 0, -1
    with TlogWriter(out) as w:
        while (m := conn.recv_match()) is not None:
            w.write(m.get_msgbuf(), getattr(m, "_timestamp", None))
            if m.get_type() == "ATTITUDE" and m.get_srcSystem() == 1:
                episode += m.time_boot_ms < last_ms  # the log's vehicle reset
                last_ms = m.time_boot_ms
                k = len(sent)
                x, y, r = -300 + k % 600, 200 - k % 400, 7  # stick back = x < 0
                w.write(gcs.manual_control_encode(1, x, y, 500, r, 0).pack(gcs))
                sent[episode, m.time_boot_ms] = (
                    y / 1000,
                    -x / 1000,
                    r / 1000,
                )  # last per frame stamp
    conn.close()
    cfg = DatasetConfig(**PLAIN, labels="shadow", shadow_manual_sysid=254)
    cols, meta = build_dataset([out], cfg, progress=False)
    assert meta["sources"][0]["counts"]["shadow_labels"] >= len(cols["u"]) > 100
    want = np.array([sent[int(e), int(round(t * 1000))]
                     for e, t in zip(cols["segment_id"], cols["t_s"], strict=True)])  # fmt: skip
    np.testing.assert_allclose(cols["u"], want, atol=1e-12)
    # Without the setting the joystick is nobody's label: no shadow labels, a clear error.
    with pytest.raises(LogFormatError, match="no labelled samples"):
        build_dataset([out], DatasetConfig(**PLAIN, labels="shadow"), progress=False)
