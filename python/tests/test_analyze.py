"""gdamp.analyze is `gdamp analyze --json`: the same library call, the same numbers."""

import dataclasses
import json

import gdamp


def test_eta_per_period_equals_gdamp_analyze_json_to_the_bit(cli, fresh_log):
    expected = json.loads(cli("analyze", "--json", fresh_log).stdout)
    a = gdamp.analyze(fresh_log)
    etas = [p["eta"] for p in expected["periods"]]
    assert len(etas) >= 2
    assert [x.hex() for x in a.eta.to_list()] == [x.hex() for x in etas]
    assert a.eta_mean == expected["eta_mean"] and a.regime == expected["regime"]
    # the whole report, not only eta; and an open log analyses the same
    assert a.to_dict() == expected
    assert gdamp.analyze(gdamp.open(fresh_log)).to_dict() == expected


def test_the_typed_report_has_a_field_for_every_key_of_the_json(fresh_log):
    a = gdamp.analyze(fresh_log)
    assert a.other == {}
    fields = {f.name for f in dataclasses.fields(a)} - {"other", "_json"}
    assert set(a.to_dict()) <= fields
    assert a.periods.height == len(a.to_dict()["periods"])
    assert a.periods.columns == list(a.to_dict()["periods"][0])
    assert a.run["particles"] == 100
