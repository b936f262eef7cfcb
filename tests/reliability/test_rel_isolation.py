"""Isolation: two campaigns at once on one machine do not hear each other, and
no node of a campaign has a socket beyond localhost.

The two campaigns (``data/rel.yaml`` and ``data/other.yaml``) have different
names, cases and grids (no common point), so any message crossing over
would show: in a journal, in a run file, or on the other's status topic.
"""
from __future__ import annotations

import ipaddress
import json
from pathlib import Path

import pytest

from campaign_util import GATE_FAILED, RUN_CAMPAIGN, domain_of, journal, node_pids
from rel_util import (OTHER_CAMPAIGN, PEERS, REL_CAMPAIGN, run_dir_announced, socket_addresses,
                      without_timings)
from test_manager.runs.mcap_log import open_run

pytestmark = [pytest.mark.dds, pytest.mark.slow]

NODE_MODULES = ("test_manager.manager_node", "stl_monitor.monitor_node", "bcmpc_ca.ca_node",
                "vessel_sim.sim_node")
GRIDS = {"rel": ("case1", [-160.0 + 40 * k for k in range(9)]),
         "other": ("radial", [-140.0 + 40 * k for k in range(8)])}


def assert_localhost_only(pid: int, who: str) -> None:
    sockets = socket_addresses(pid)
    assert sockets, f"{who} has no inet socket: is it a DDS participant?"
    beyond = [s for s in sockets if not ipaddress.ip_address(s[1]).is_loopback]
    assert not beyond, f"{who} (pid {pid}) has sockets beyond localhost: {beyond}"


def long_other(tmp_path) -> Path:
    """data/other.yaml with runs three times as long (seconds of wall time each), so
    that its nodes are still up when they are inspected after its first run."""
    text = OTHER_CAMPAIGN.read_text()
    assert "{duration: 150}" in text
    campaign = tmp_path / "other_long.yaml"
    campaign.write_text(text.replace("{duration: 150}", "{duration: 450}"))
    return campaign


def test_two_campaigns_at_once_do_not_hear_each_other(spawn, tmp_path, reference):
    benches = {name: spawn(f"campaign_{name}", RUN_CAMPAIGN, "--campaign", str(path), "--out",
                           str(tmp_path / name), "--verbose")
               for name, path in (("rel", REL_CAMPAIGN), ("other", long_other(tmp_path)))}
    run_dirs = {name: run_dir_announced(bench) for name, bench in benches.items()}
    domains = {}
    for name, bench in benches.items():
        bench.wait_for(r"ROS domain \d+", timeout=60)
        domains[name] = domain_of(bench.output())
    assert domains["rel"] != domains["other"]
    listeners = {name: spawn(f"status_{name}", str(PEERS / "status_listener.py"), "600",
                             env={"ROS_DOMAIN_ID": str(domain)})
                 for name, domain in domains.items()}

    # While "other" runs (two long runs to go): its four nodes and its orchestrator
    # listen on localhost only. ("rel" must stay the undisturbed reference campaign,
    # whose runs are over within a second or two of its first.)
    benches["other"].wait_for(r"radial/safety: 1 sims", timeout=180)
    for module in NODE_MODULES:
        pids = node_pids(module, domains["other"])
        assert len(pids) == 1, (module, pids)
        assert_localhost_only(pids[0], module)
    assert_localhost_only(benches["other"].pid, "run_campaign.py (its status listener)")

    # rel.yaml falsifies wide_berth (the default gate fails); other.yaml has no such rule.
    for name, bench in benches.items():
        assert bench.wait(timeout=300) == (GATE_FAILED if name == "rel" else 0), bench.output()
    for name, run_dir in run_dirs.items():
        case, grid = GRIDS[name]
        records = journal(run_dir)
        assert records and all(r["case"] == case and r["parameters"]["theta"] in grid
                               for r in records), records
        header = json.loads((run_dir / "journal.jsonl").read_text().splitlines()[0])
        assert header["campaign"] == name
        for record in records:  # every recorded sample is of the run itself
            runs = {msg.run_id for _, _, msg in
                    open_run(run_dir / record["mcap"]).messages(["/sim/truth"])}
            assert runs == {record["run_id"]}, (record["mcap"], runs)
        heard = [json.loads(line) for line in listeners[name].output().splitlines()
                 if line.startswith("{")]
        assert heard and {h["campaign"] for h in heard} == {name}, heard
    # Run beside another campaign, "rel" is still exactly the undisturbed campaign.
    assert without_timings(journal(run_dirs["rel"])) == without_timings(journal(reference))
