"""Plumbing shared by the three processes: typed configs, errors, tlog files,
and a thin adapter over pymavlink. No flight math lives here (see flightmath)."""
