"""`lint --format sarif` is SARIF 2.1.0 that GitHub code scanning accepts.

The official schema (oasis-tcs/sarif-spec, Schemata/sarif-schema-2.1.0.json, 110 KB) is not
available offline here, so `SARIF_SUBSET` below restates the parts of it this tool emits — the
same property names, types, enums, minimums and `additionalProperties: false` — and the tests
add the requirements GitHub documents for uploads.
"""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest

from macoplanner.cli import main

SPECS = Path(__file__).parent / "specs"

_MESSAGE = {"type": "object", "additionalProperties": False,
            "properties": {"text": {"type": "string"}, "markdown": {"type": "string"},
                           "id": {"type": "string"}},
            "anyOf": [{"required": ["text"]}, {"required": ["id"]}]}
_MULTIFORMAT = {"type": "object", "additionalProperties": False, "required": ["text"],
                "properties": {"text": {"type": "string"}, "markdown": {"type": "string"}}}
_LEVEL = {"enum": ["none", "note", "warning", "error"]}
_BAG = {"type": "object"}

SARIF_SUBSET = {
    "$schema": "http://json-schema.org/draft-07/schema#",
    "type": "object", "additionalProperties": False, "required": ["version", "runs"],
    "properties": {
        "$schema": {"type": "string", "format": "uri"},
        "version": {"enum": ["2.1.0"], "type": "string"},
        "runs": {"type": ["array", "null"], "items": {"$ref": "#/definitions/run"}},
        "properties": _BAG,
    },
    "definitions": {
        "run": {"type": "object", "additionalProperties": False, "required": ["tool"],
                "properties": {"tool": {"$ref": "#/definitions/tool"},
                               "results": {"type": ["array", "null"],
                                           "items": {"$ref": "#/definitions/result"}},
                               "properties": _BAG}},
        "tool": {"type": "object", "additionalProperties": False, "required": ["driver"],
                 "properties": {"driver": {"$ref": "#/definitions/toolComponent"},
                                "properties": _BAG}},
        "toolComponent": {
            "type": "object", "additionalProperties": False, "required": ["name"],
            "properties": {"name": {"type": "string"}, "version": {"type": "string"},
                           "informationUri": {"type": "string", "format": "uri"},
                           "rules": {"type": "array", "uniqueItems": True,
                                     "items": {"$ref": "#/definitions/reportingDescriptor"}},
                           "properties": _BAG}},
        "reportingDescriptor": {
            "type": "object", "additionalProperties": False, "required": ["id"],
            "properties": {"id": {"type": "string"}, "name": {"type": "string"},
                           "shortDescription": _MULTIFORMAT, "fullDescription": _MULTIFORMAT,
                           "help": _MULTIFORMAT, "helpUri": {"type": "string"},
                           "defaultConfiguration": {
                               "type": "object", "additionalProperties": False,
                               "properties": {"enabled": {"type": "boolean"},
                                              "level": _LEVEL,
                                              "rank": {"type": "number", "minimum": -1,
                                                       "maximum": 100},
                                              "properties": _BAG}},
                           "properties": _BAG}},
        "result": {
            "type": "object", "additionalProperties": False, "required": ["message"],
            "properties": {"ruleId": {"type": "string"},
                           "ruleIndex": {"type": "integer", "minimum": -1},
                           "level": _LEVEL, "message": _MESSAGE,
                           "locations": {"type": "array",
                                         "items": {"$ref": "#/definitions/location"}},
                           "properties": _BAG}},
        "location": {"type": "object", "additionalProperties": False,
                     "properties": {"physicalLocation":
                                    {"$ref": "#/definitions/physicalLocation"},
                                    "message": _MESSAGE, "properties": _BAG}},
        "physicalLocation": {
            "type": "object", "additionalProperties": False,
            "properties": {"artifactLocation": {"$ref": "#/definitions/artifactLocation"},
                           "region": {"$ref": "#/definitions/region"}, "properties": _BAG},
            "anyOf": [{"required": ["artifactLocation"]}]},
        "artifactLocation": {"type": "object", "additionalProperties": False,
                             "properties": {"uri": {"type": "string",
                                                    "format": "uri-reference"},
                                            "uriBaseId": {"type": "string"},
                                            "index": {"type": "integer", "minimum": -1},
                                            "properties": _BAG}},
        "region": {"type": "object", "additionalProperties": False,
                   "properties": {"startLine": {"type": "integer", "minimum": 1},
                                  "startColumn": {"type": "integer", "minimum": 1},
                                  "endLine": {"type": "integer", "minimum": 1},
                                  "endColumn": {"type": "integer", "minimum": 1},
                                  "charOffset": {"type": "integer", "minimum": -1},
                                  "charLength": {"type": "integer", "minimum": 0},
                                  "properties": _BAG}},
    },
}


def sarif(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, dict]:
    rc = main(["lint", "--no-audit", "--format", "sarif", *argv])
    return rc, json.loads(capsys.readouterr().out)


@pytest.fixture(params=["e010_undefined_name", "e021_overlapping_modes", "w040_missing_provenance"])
def findings(request: pytest.FixtureRequest, capsys: pytest.CaptureFixture[str]) -> dict:
    rc, doc = sarif(capsys, str(SPECS / "lint" / f"{request.param}.maco"))
    assert rc in (0, 1)
    return doc


def test_sarif_follows_the_schema_subset(findings: dict) -> None:
    jsonschema.Draft7Validator.check_schema(SARIF_SUBSET)
    jsonschema.validate(findings, SARIF_SUBSET)


def test_sarif_meets_github_upload_requirements(findings: dict) -> None:
    assert findings["version"] == "2.1.0"
    (run,) = findings["runs"]
    driver = run["tool"]["driver"]
    assert driver["name"] == "macoplanner"
    rule_ids = [r["id"] for r in driver["rules"]]
    assert len(rule_ids) == len(set(rule_ids))
    assert run["results"]
    for res in run["results"]:
        assert res["ruleId"] in rule_ids
        assert driver["rules"][res["ruleIndex"]]["id"] == res["ruleId"]
        assert res["message"]["text"]
        (loc,) = res["locations"]
        phys = loc["physicalLocation"]
        assert phys["artifactLocation"]["uri"].endswith(".maco")
        region = phys["region"]
        assert region["startLine"] >= 1 and region["startColumn"] >= 1
        assert (region["endLine"], region["endColumn"]) > (region["startLine"],
                                                           region["startColumn"])
    for rule in driver["rules"]:
        assert rule["shortDescription"]["text"] and rule["fullDescription"]["text"]


def test_sarif_levels_match_severities(capsys: pytest.CaptureFixture[str]) -> None:
    _, doc = sarif(capsys, str(SPECS / "lint" / "w040_missing_provenance.maco"))
    assert [r["level"] for r in doc["runs"][0]["results"]] == ["warning"]


def test_sarif_clean_run_and_inventory(capsys: pytest.CaptureFixture[str]) -> None:
    rc, doc = sarif(capsys, str(SPECS / "example.maco"), "--summary")
    assert rc == 0
    jsonschema.validate(doc, SARIF_SUBSET)
    (run,) = doc["runs"]
    assert run["results"] == [] and run["tool"]["driver"]["rules"] == []
    assert run["properties"]["inventory"][0]["device"] == "toy"
