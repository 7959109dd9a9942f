"""Reports from a run's bag: the paper's figures, the comparison tables, report.md/html.

Reads the bag with rosbags alone; lg_ros.model is used only to simulate a conventional
baseline drop that the bag lacks.
"""
from lg_ros.report.build import Report, build_report
from lg_ros.report.bag import RunBag, read_run

__all__ = ['Report', 'RunBag', 'build_report', 'read_run']
