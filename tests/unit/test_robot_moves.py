"""The robots workflow's pieces without a solve: a move's config keys (checked, and the
same move from the command-line flags the rule passes), the table row's checks, the
report's words for an uncertified move, the URDF chain that is drawn, the CLI's exits."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
import yaml

from sto.cli.app import build_parser, main
from sto.cli.robots import _entry_from_flags, robot_flags
from sto.errors import InputError
from sto.io.robot_tables import robot_row
from sto.robots.kinematics import chain_links
from sto.robots.moves import move_joints, move_spec
from sto.robots.report import robots_section
from sto.robots.urdf import planar_urdf

REPO = Path(__file__).resolve().parents[2]
UR5 = {
    "robot": "ur5",
    "joints": ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint"],
    "locked_deg": {"wrist_1_joint": -90, "wrist_2_joint": 90, "wrist_3_joint": 0},
    "time_unit_s": 0.1,
    "q0_deg": [0, -90, 0],
    "qf_deg": [45, -90, 45],
    "rough_tf": 5.0,
}
PLANAR = {"robot": "planar", "links": 3, "payload": 1.0, "gravity": 0.0}
PLANAR |= {"q0_deg": [0, 0, 0], "qf_deg": [90, -45, 45], "rough_tf": 2.0}


@pytest.mark.parametrize("entry", [UR5, PLANAR], ids=["ur5", "planar"])
def test_the_rules_flags_pose_the_config_entry(entry):
    flags = robot_flags("m", entry).split()
    a = build_parser().parse_args(["robot", "solve", *flags, "--out", "x.json"])
    assert a.name == "m"
    assert move_spec("m", _entry_from_flags(a)) == move_spec("m", entry)


def test_every_move_of_the_configs_is_a_valid_spec():
    for name in ("robots.yaml", "robots_smoke.yaml"):
        with open(REPO / "config" / name) as f:
            moves = yaml.safe_load(f)["robots"]["moves"]
        for name, entry in moves.items():
            spec = move_spec(name, entry)
            assert len(move_joints(spec)) == len(spec.q0_deg), name


@pytest.mark.parametrize(
    "change, key",
    [
        ({"robot": "ur6"}, "robots.moves.m.robot"),
        ({"qf_deg": [1, 2]}, "robots.moves.m.qf_deg"),
        ({"speed": 1}, "robots.moves.m"),
        ({"time_unit_s": 0}, "robots.moves.m.time_unit_s"),
        ({"links": 9}, "robots.moves.m.links"),
    ],
)
def test_a_bad_entry_names_its_key(change, key):
    with pytest.raises(InputError, match=key.replace(".", r"\.")):
        move_spec("m", {**PLANAR, **change})


def _record(**over) -> dict:
    rec = {
        "move": "m",
        "spec": {"robot": "planar"},
        "joints": ["joint_1", "joint_2"],
        "time_unit_s": 1.0,
        "tf": 3.0,
        "switches": [[1.0], [0.5, 2.0]],
        "signs0": [1, -1],
        "status": "not converged: switching",
        "certified": False,
        "certificate": {"terminal_residual": 1e-14, "singular_arcs": [["u_joint_2", 1.0, 1.5]]},
        "collocation": {"N": 40, "tf": 3.01, "success": True, "status": "Solve_Succeeded"},
    }
    return rec | over


def test_the_row_checks_the_record():
    row = robot_row(_record())
    assert row["switch_counts"] == [1, 2] and row["singular_joints"] == ["joint_2"]
    assert row["tf_collocation_minus_sto"] == pytest.approx(0.01)
    with pytest.raises(InputError, match="certified"):
        robot_row(_record(certified=True))
    with pytest.raises(InputError, match="switches of joint_2"):
        robot_row(_record(switches=[[1.0], [2.0, 0.5]]))
    with pytest.raises(InputError, match="one list per joint"):
        robot_row(_record(switches=[[1.0]]))


def test_the_report_names_an_uncertified_move():
    df = pd.DataFrame(
        [
            robot_row(_record()),
            robot_row(_record(move="n", status="strict local minimum", certified=True)),
        ]
    )
    text = robots_section(df)
    assert "not converged: switching (not certified)" in text
    assert "Not certified (1 of 2): m" in text
    assert "joint_2 [1.000, 1.500]" in text


def test_the_drawn_chain_of_a_planar_arm():
    # the tip frame and the payload are leaves at the same place, the end of link 3
    assert chain_links(planar_urdf(3, payload=1.0)) == [
        "base_link",
        "link_1",
        "link_2",
        "link_3",
        "tip",
    ]


def test_cli_exits(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(["robot", "--help"])
    assert e.value.code == 0
    assert (
        main(
            [
                "robot",
                "solve",
                "--config",
                str(tmp_path / "no.yaml"),
                "--move",
                "a",
                "--out",
                str(tmp_path / "a.json"),
            ]
        )
        == 2
    )
    assert "--config" in capsys.readouterr().err
    assert (
        main(
            [
                "robot",
                "solve",
                "--name",
                "a",
                "--robot",
                "planar",
                "--q0-deg",
                "0",
                "--qf-deg",
                "0",
                "1",
                "--out",
                str(tmp_path / "a.json"),
            ]
        )
        == 2
    )
