"""DO-365 well clear as DAIDALUS evaluates it: configurations, scenarios, detection, alerting.

losca's own Python, written from a description of DAIDALUS v2.0.4's algorithms; the bundled
configurations (``data/``) are NASA's, under the NASA Open Source Agreement v1.3 (``data/NOTICE.md``).
"""

from .alerting import COLUMNS, AlertRow, alerting_rows, conflict_interval, format_csv, row_dict
from .config import Configuration, Detector, WellClearError, builtin_configurations, load_configuration, parse_configuration
from .daa import load_scenario, parse_scenario

__all__ = [
    "COLUMNS", "AlertRow", "Configuration", "Detector", "WellClearError", "alerting_rows", "builtin_configurations", "conflict_interval",
    "format_csv", "load_configuration", "load_scenario", "parse_configuration", "parse_scenario", "row_dict",
]  # fmt: skip
