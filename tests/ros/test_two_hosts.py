"""Two hosts and a partition, for real: network namespaces joined by a veth pair.

The simulator runs in one namespace ("host A"), the optimiser and the recorder in the
other ("host B"); the only way between them is the veth link, with addresses from a
private range picked here and a multicast route on each side. Discovery crosses the link
by multicast (ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET) or by ROS_STATIC_PEERS alone: that run
keeps automatic discovery on each host (LOCALHOST), since SUBNET's multicast reaches the
other side with or without a route, and this machine has no packet filter to stop it.
Every run's Pareto set must equal a one-host run's (all three nodes in one namespace),
also after the link was cut for longer than the optimiser's service_timeout, once during
SCM and once while the knee designs' drops are published.
Needs root (`ip netns`), as CI has.
"""
from __future__ import annotations

import ipaddress
import os
import random
import secrets
import subprocess
import sys
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
import yaml

from lg_ros.pipeline.processes import (NodeProcess, executable, private_domain_id, ros_args,
                                       start_node)
from support import REPO

# 3^4 cells mapped 4 per batch: seconds of drops in 21 batches, so a cut lands mid-SCM.
SCM = {'divisions': 3, 'levels': 0, 'fd_scheme': 'forward', 'batch_size': 4, 'knee_k': 2}
SERVICE_TIMEOUT = 2.0   # [s] the optimiser's, so an outage is noticed quickly
OUTAGE = 3 * SERVICE_TIMEOUT
PUBLISH_RATE_HZ = 100.0   # published drops of 501 samples: each well inside the timeout
PUBLISH_PACE = 2.0   # real_time_factor of the partition run: 2.5 s a drop, > the timeout
SERIES = ('/landing_gear/gear_state', '/landing_gear/tire_force', '/landing_gear/strut_stress')
WATCHER = REPO / 'tests' / 'support' / 'progress_watcher.py'
pytestmark = [pytest.mark.timeout(300), pytest.mark.serial]


def ip(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    return subprocess.run(['ip', *args], capture_output=True, text=True, check=check)


def our_namespaces(prefix: str) -> list[str]:
    return [line.split()[0] for line in ip('netns', 'list').stdout.splitlines()
            if line.startswith(prefix)]


@dataclass
class Host:
    """One network namespace with one end of the veth pair."""

    netns: str
    link: str
    address: ipaddress.IPv4Interface


@dataclass
class Network:
    """Two namespaces joined by a veth pair; nothing else is reachable from either."""

    prefix: str
    a: Host
    b: Host
    made: list[str] = field(default_factory=list)

    @classmethod
    def create(cls) -> 'Network':
        token = f'{os.getpid() % 10000}{secrets.token_hex(2)}'
        prefix = f'lgrn{token}'
        subnet = _free_subnet()
        hosts = list(subnet.hosts())
        net = cls(prefix, Host(f'{prefix}a', f'v{token}a', ipaddress.IPv4Interface(
            f'{hosts[0]}/{subnet.prefixlen}')), Host(f'{prefix}b', f'v{token}b',
            ipaddress.IPv4Interface(f'{hosts[1]}/{subnet.prefixlen}')))
        try:
            for host in (net.a, net.b):
                ip('netns', 'add', host.netns)
                net.made.append(host.netns)
            ip('link', 'add', net.a.link, 'netns', net.a.netns, 'type', 'veth',
               'peer', 'name', net.b.link, 'netns', net.b.netns)
            for host in (net.a, net.b):
                ip('-n', host.netns, 'link', 'set', 'lo', 'up')
                ip('-n', host.netns, 'addr', 'add', str(host.address), 'dev', host.link)
                ip('-n', host.netns, 'link', 'set', host.link, 'up')
                # discovery's multicast (239.255.0.1) goes out on the link
                ip('-n', host.netns, 'route', 'add', '224.0.0.0/4', 'dev', host.link)
        except BaseException:
            net.remove()
            raise
        return net


    def link(self, up: bool) -> None:
        ip('-n', self.a.netns, 'link', 'set', self.a.link, 'up' if up else 'down')

    def remove(self) -> None:
        for netns in self.made:
            ip('netns', 'del', netns, check=False)
        self.made.clear()


def _free_subnet() -> ipaddress.IPv4Network:
    """A random /24 in 10.0.0.0/8 that no route of this host's own namespace touches."""
    used = [ipaddress.ip_network(line.split()[0], strict=False)
            for line in ip('-4', 'route', 'show', 'table', 'all').stdout.splitlines()
            if line and line.split()[0][0].isdigit()]
    rng = random.SystemRandom()
    while True:
        subnet = ipaddress.ip_network(f'10.{rng.randrange(256)}.{rng.randrange(256)}.0/24')
        if not any(subnet.overlaps(u) for u in used if u.prefixlen > 0):
            return subnet


@pytest.fixture(scope='module')
def network():
    if os.geteuid() != 0:
        pytest.fail('the two-host test needs root for ip netns (CI runs as root)')
    net = Network.create()
    try:
        yield net
    finally:
        net.remove()
        assert our_namespaces(net.prefix) == [], 'a network namespace was left behind'


@dataclass
class Run:
    """One optimisation: node processes started with `ip netns exec`, and its bag."""

    bag_dir: Path
    progress: list[tuple[str, int]]   # (status, cells_done) of every ScmProgress
    pareto: np.ndarray                # Pareto designs, rows sorted
    drop_ids: list[int]               # of every DropResult
    samples: dict[tuple[str, int], int] = field(default_factory=dict)   # (topic, drop) -> n


def node_env(domain: int, peers: str = '') -> dict[str, str]:
    """Multicast discovery on the subnet; or, given peers, across the link only to them."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED='1',
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST' if peers else 'SUBNET',
               AMENT_PREFIX_PATH=os.environ.get('AMENT_PREFIX_PATH', sys.prefix))
    env.pop('ROS_STATIC_PEERS', None)
    if peers:
        env['ROS_STATIC_PEERS'] = peers
    env['PYTHONPATH'] = os.pathsep.join(filter(None, [str(REPO), env.get('PYTHONPATH')]))
    return env


class Optimisation:
    """Simulator on `sim_host`, optimiser and recorder on `opt_host` (maybe the same)."""

    def __init__(self, tmp: Path, name: str, sim_host: Host, opt_host: Host,
                 static_peers: bool = False, simulator_params: dict | None = None) -> None:
        self.name, self.tmp = name, tmp
        self.simulator_params = simulator_params or {}
        self.bags = tmp / 'bags'
        self.log_dir = self.bags / '.logs' / name
        self.state = self.bags / f'{name}.state'
        tmp.mkdir(parents=True, exist_ok=True)
        self.scm = tmp / 'scm.yaml'
        self.scm.write_text(yaml.safe_dump(SCM))
        domain = private_domain_id()
        two = sim_host is not opt_host
        self.sim_env = node_env(domain, str(opt_host.address.ip) if static_peers and two else '')
        self.opt_env = node_env(domain, str(sim_host.address.ip) if static_peers and two else '')
        self.sim_host, self.opt_host = sim_host, opt_host
        self.procs: dict[str, NodeProcess] = {}

    def _start(self, name: str, host: Host, env: dict, exe: str, args: list[str]) -> None:
        self._start_command(name, host, env, [str(executable(exe)), *args])

    def _start_command(self, name: str, host: Host, env: dict, command: list[str]) -> None:
        self.procs[name] = start_node(name, ['ip', 'netns', 'exec', host.netns, *command],
                                      env, self.log_dir / f'{name}.log')

    def start(self) -> None:
        from lg_ros.paths import config_path
        self._start('recorder', self.opt_host, self.opt_env, 'recorder_node', ros_args(
            [config_path('recorder.yaml')], {'run_name': self.name, 'bags_dir': str(self.bags)}))
        self._start('simulator', self.sim_host, self.sim_env, 'simulator_node', ros_args(
            [config_path('gear.yaml'), config_path('simulator.yaml')],
            {'min_subscribers': 1, 'publish_rate_hz': PUBLISH_RATE_HZ, **self.simulator_params}))
        self._start('optimiser', self.opt_host, self.opt_env, 'optimiser_node', ros_args(
            [config_path('optimiser.yaml')], {
                'run_name': self.name, 'bags_dir': str(self.bags), 'state_dir': str(self.state),
                'scm_config': str(self.scm), 'autostart': True,
                'service_timeout': SERVICE_TIMEOUT, 'wait_log_period': 1.0,
                'evaluate_services': ['/landing_gear/simulator/evaluate']}))

    def watch_progress(self) -> None:
        """A progress subscriber beside the optimiser: what a monitor on host B sees."""
        self._start_command('progress', self.opt_host, self.opt_env,
                            [sys.executable, str(WATCHER)])

    def progress_seen(self) -> list[tuple[str, int]]:
        lines = self.procs['progress'].log_path.read_text(errors='replace').splitlines()
        return [(status, int(cells)) for status, _, cells in
                (line.rpartition('\t') for line in lines) if status and cells.isdigit()]

    def optimiser_log(self) -> str:
        return self.procs['optimiser'].log_path.read_text(errors='replace')

    def wait(self, what: str, until, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        while not until():
            for name, proc in self.procs.items():
                assert proc.running(), f'{name} exited while waiting for {what}:\n' + \
                    proc.log_tail(40)
            assert time.monotonic() < deadline, f'no {what} in {timeout:.0f} s:\n' + \
                self.optimiser_log()[-4000:]
            time.sleep(0.02)

    def finish(self, timeout: float = 120.0) -> Run:
        self.wait('finished run', lambda: 'autostart run done' in self.optimiser_log()
                  or 'optimisation failed' in self.optimiser_log(), timeout)
        assert 'optimisation failed' not in self.optimiser_log(), self.optimiser_log()[-4000:]
        if 'progress' in self.procs:   # a monitor sees the end before the nodes go
            self.wait("'done' on the progress topic", lambda: any(
                status == 'done' for status, _ in self.progress_seen()), 30)
        # A run of a few seconds may end before the recorder has discovered the optimiser;
        # its latched outputs reach the recorder once it has, so stop only then.
        recorder_log = self.procs['recorder'].log_path
        self.wait('the recorder recording the Pareto set', lambda: 'recording '
                  '/landing_gear/scm/pareto' in recorder_log.read_text(errors='replace'), 30)
        codes = self.stop()
        assert codes['recorder'] == 0, self.procs['recorder'].log_tail(40)
        return read_run(self.bags / self.name)

    def stop(self) -> dict[str, int]:
        """Optimiser, simulator (it waits for the recorder's acks), then the recorder."""
        return {name: self.procs[name].stop(30.0) for name in
                ('progress', 'optimiser', 'simulator', 'recorder') if name in self.procs}


def read_run(bag_dir: Path) -> Run:
    from rosbags.highlevel import AnyReader
    progress, pareto, drop_ids, samples = [], None, [], Counter()
    with AnyReader([bag_dir]) as reader:
        wanted = [c for c in reader.connections if c.topic in (
            '/landing_gear/scm/progress', '/landing_gear/scm/pareto', '/landing_gear/drop_result',
            *SERIES)]
        for connection, _, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, connection.msgtype)
            if connection.topic in SERIES:
                samples[connection.topic, int(msg.drop_id)] += 1
            elif connection.topic.endswith('progress'):
                progress.append((msg.status, int(msg.cells_done)))
            elif connection.topic.endswith('pareto'):
                pareto = msg
            else:
                drop_ids.append(int(msg.drop_id))
    assert pareto is not None, f'no ParetoSet in {bag_dir}'
    return Run(bag_dir, progress, sorted_rows(pareto.designs), drop_ids, dict(samples))


def sorted_rows(x) -> np.ndarray:
    x = np.asarray(x, dtype=float).reshape(-1, 4)
    return x[np.lexsort(x.T[::-1])]


@pytest.fixture
def optimisation(tmp_path):
    """optimisation(name, sim_host, opt_host, static_peers=False); stopped at teardown."""
    runs: list[Optimisation] = []

    def make(*args, **kwargs) -> Optimisation:
        runs.append(Optimisation(tmp_path / f'run{len(runs)}', *args, **kwargs))
        return runs[-1]

    yield make
    for run in runs:
        run.stop()


@pytest.fixture(scope='module')
def one_host(network, tmp_path_factory) -> Run:
    """The reference: simulator, optimiser and recorder on host B alone."""
    run = Optimisation(tmp_path_factory.mktemp('one_host'), 'one_host', network.b, network.b)
    try:
        run.start()
        done = run.finish()
    finally:
        run.stop()
    assert len(done.pareto)
    return done


def test_network_reaches_nothing_but_the_other_namespace(network):
    for host in (network.a, network.b):
        links = ip('-n', host.netns, '-o', 'link', 'show').stdout
        assert sorted(line.split(':')[1].strip().split('@')[0] for line in links.splitlines()
                      ) == sorted(['lo', host.link])
        routes = {line.split()[0] for line in ip('-n', host.netns, '-4', 'route', 'show')
                  .stdout.splitlines()}
        assert routes == {str(host.address.network), '224.0.0.0/4'}   # no default route


def test_simulator_on_another_host_found_by_multicast(network, one_host, optimisation):
    run = optimisation('multicast', network.a, network.b)
    run.start()
    assert run.finish().pareto.tolist() == one_host.pareto.tolist()


def test_simulator_on_another_host_found_by_static_peers(network, one_host, optimisation):
    run = optimisation('static_peers', network.a, network.b, static_peers=True)
    run.start()
    assert run.finish().pareto.tolist() == one_host.pareto.tolist()


def test_link_cut_mid_run_the_optimiser_waits_and_carries_on(network, one_host, optimisation):
    from lg_ros.report.analysis import select
    from lg_ros.report.bag import read_run as read_report_run
    from lg_ros.report.counts import count_drops

    from lg_ros.model import load_gear_params

    # Paced so that each published drop takes longer than service_timeout.
    cut = optimisation('partition', network.a, network.b,
                       simulator_params={'real_time_factor': PUBLISH_PACE})
    cut.watch_progress()
    cut.start()
    # Mid-SCM: once its first batch of cells is mapped.
    cut.wait('the first batch mapped', lambda: any(
        status == 'running' and cells > 0 for status, cells in cut.progress_seen()), 120)
    seen = cut_link(network, cut)
    # Again while the knee designs are published, after the two baselines' drops.
    cut.wait('the Pareto set', lambda: 'Pareto set:' in cut.optimiser_log(), 120)
    time.sleep(2 * load_gear_params().Tf / PUBLISH_PACE + 1.0)
    seen_publishing = cut_link(network, cut)
    partitioned = cut.finish()
    assert partitioned.pareto.tolist() == one_host.pareto.tolist()
    after = [status for status, _ in cut.progress_seen()[seen:]]
    assert 'running' in after[after.index('waiting for simulators'):] and after[-1] == 'done'
    after = [status for status, _ in cut.progress_seen()[seen_publishing:]]
    assert 'running' in after[after.index('waiting for simulators'):] and after[-1] == 'done'
    # The bag, recorded on host B, has the same story (cells mapped: not the start-up wait).
    assert any(status == 'waiting for simulators' and cells > 0
               for status, cells in partitioned.progress)
    assert partitioned.progress[-1][0] == 'done'
    assert 'no simulator answered' not in cut.optimiser_log()   # no design given up
    # Designs re-sent across the cut may be answered twice: the report counts them apart.
    bag = read_report_run(partitioned.bag_dir)
    counts = count_drops(bag, select(bag))
    ids = partitioned.drop_ids
    assert counts.messages == len(ids) and counts.repeats == len(ids) - len(set(ids))
    assert len(counts.evaluations) == bag.run_config['result']['evaluations']
    assert set(counts.published) == set(bag.series) and len(counts.scales_baseline) == 1
    # The drop in flight across the second cut was waited for, not re-sent: every published
    # drop is in the bag once and whole.
    assert 're-sending it when' not in cut.optimiser_log()
    assert len(counts.published) == 2 + SCM['knee_k']
    assert all(ids.count(i) == 1 for i in counts.published), ids
    whole = round(load_gear_params().Tf * PUBLISH_RATE_HZ) + 1
    assert {(t, i): partitioned.samples.get((t, i)) for t in SERIES for i in counts.published
            } == {(t, i): whole for t in SERIES for i in counts.published}
    assert {i for _, i in partitioned.samples} == set(counts.published)


def cut_link(network: Network, run: Optimisation) -> int:
    """Cut the link until the optimiser says it waits, for OUTAGE s at least, and bring it
    back mid-run; the number of progress messages seen before the cut."""
    network.link(False)
    cut_at, seen = time.monotonic(), len(run.progress_seen())
    run.wait("'waiting for simulators' on the progress topic", lambda: any(
        status == 'waiting for simulators' for status, _ in run.progress_seen()[seen:]), 60)
    time.sleep(max(0.0, OUTAGE - (time.monotonic() - cut_at)))
    assert 'autostart run done' not in run.optimiser_log()
    network.link(True)
    return seen

