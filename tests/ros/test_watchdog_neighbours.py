"""watchdog_node beside other ROS nodes: a status on /diagnostics that does not name its
process is not watched, so a neighbour that stops reporting is neither killed nor an error,
while an lg_ros-style report that goes silent still gets its process killed."""
from __future__ import annotations

import subprocess
import time

HANG = 3.0     # [s] the watchdog's hang_timeout, its shortest (three heartbeats)


def test_only_reports_that_name_their_process_are_watched(start_node, ros):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    from lg_ros.nodes.diagnostics import process_identity
    from lg_ros.nodes.qos import diagnostics_qos
    from support.ros_helpers import wait_for
    sleeper = subprocess.Popen(['sleep', '120'])
    reports: list[tuple[float, dict[str, str]]] = []

    def on_report(msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name == '/landing_gear/watchdog':
                reports.append((time.monotonic(), {kv.key: kv.value for kv in status.values}))

    watch = ros.node.create_subscription(DiagnosticArray, '/diagnostics', on_report,
                                         diagnostics_qos())
    # transient-local, as lg_ros reports, so that the watchdog hears both whatever it asks
    publisher = ros.node.create_publisher(DiagnosticArray, '/diagnostics', diagnostics_qos())
    neighbour = DiagnosticStatus(name='radar: link', message='ok', values=[
        KeyValue(key='host', value=process_identity()['host'])])
    lg_style = DiagnosticStatus(name='/landing_gear/sleeper', message='ok', values=[
        KeyValue(key=k, value=v) for k, v in process_identity(sleeper.pid).items()])
    timer = ros.node.create_timer(0.2, lambda: publisher.publish(
        DiagnosticArray(status=[neighbour, lg_style])))
    try:
        watchdog = start_node('watchdog_node', '-p', f'hang_timeout:={HANG}')
        wait_for(lambda: any(v.get('watched') == '1' for _, v in reports), 60,
                 'the watchdog to watch the sleeper alone')
        ros.node.destroy_timer(timer)
        timer = None
        silent_from = time.monotonic()
        sleeper.wait(timeout=HANG + 30)     # killed for its silence
        assert sleeper.returncode == -9
        wait_for(lambda: any(t > silent_from + HANG + 2.0 for t, _ in reports), 30,
                 'a watchdog report after the neighbour was silent for hang_timeout')
    finally:
        if timer is not None:
            ros.node.destroy_timer(timer)
        ros.node.destroy_publisher(publisher)
        ros.node.destroy_subscription(watch)
        sleeper.kill()
    latest = reports[-1][1]
    assert latest['killed'] == '1' and latest['last_error'] == '', latest
    log = watchdog.output()
    assert '/landing_gear/sleeper (pid' in log and 'radar' not in log, log
