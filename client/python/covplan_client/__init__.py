"""covplan_client: a thin Python client of the covplan service (upload, plan, watch, fetch).

The generated messages are in the `covplan.v1` package beside this one (built by the project's
CMake into build/python); see client.py.
"""
from covplan_client.client import (Client, ConversionFailed, CovplanError, plan_json,
                                   request_id_for)

__all__ = ["Client", "ConversionFailed", "CovplanError", "plan_json", "request_id_for"]
