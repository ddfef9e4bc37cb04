"""The match-graph profile: a hand-built database with a known bridge, and the real brighton_beach."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import networkx as nx
import numpy as np
import pycolmap
import pytest
from helpers import assert_one_line_error, run_cli

from colmap_holdout.db import open_readonly
from colmap_holdout.experiments.graph import graph_database, read_match_graph

NAMES = ["a.jpg", "b.jpg", "c.jpg", "d.jpg", "e.jpg", "f.jpg", "g.jpg"]
#: Two triangles joined by the bridge c-d (weak: 20 inliers); g.jpg matches nothing.
EDGES = {("a.jpg", "b.jpg"): 100, ("a.jpg", "c.jpg"): 120, ("b.jpg", "c.jpg"): 80, ("c.jpg", "d.jpg"): 20,
         ("d.jpg", "e.jpg"): 90, ("d.jpg", "f.jpg"): 60, ("e.jpg", "f.jpg"): 70}


def build_database(path: Path) -> Path:
    """A COLMAP database with images and verified two-view geometries only (written by pycolmap)."""
    database = pycolmap.Database.open(str(path))
    camera = pycolmap.Camera.create_from_model_id(1, pycolmap.CameraModelId.PINHOLE, 500.0, 640, 480)
    camera_id = database.write_camera(camera)
    ids = {name: database.write_image(pycolmap.Image(name=name, camera_id=camera_id)) for name in NAMES}
    for (first, second), inliers in EDGES.items():
        matches = np.stack([np.arange(inliers), np.arange(inliers)], axis=1).astype(np.uint32)
        geometry = pycolmap.TwoViewGeometry(config=pycolmap.TwoViewGeometryConfiguration.CALIBRATED,
                                            inlier_matches=matches)
        database.write_two_view_geometry(ids[first], ids[second], geometry)
    database.close()
    return path


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def laplacian_second_eigenvalue(edges: list[tuple[str, str]]) -> float:
    """The Fiedler value from a dense eigen-decomposition (an independent check of networkx's solver)."""
    nodes = sorted({n for e in edges for n in e})
    laplacian = np.zeros((len(nodes), len(nodes)))
    for u, v in edges:
        i, j = nodes.index(u), nodes.index(v)
        laplacian[i, j] = laplacian[j, i] = -1.0
        laplacian[i, i] += 1.0
        laplacian[j, j] += 1.0
    return float(np.linalg.eigvalsh(laplacian)[1])


def match_edges(database: Path, min_inliers: int) -> tuple[set[str], dict[tuple[str, str], int]]:
    """Every image name, and the pairs with at least ``min_inliers`` verified inliers, read by SQL."""
    connection = open_readonly(database)
    try:
        names = dict(connection.execute("SELECT image_id, name FROM images"))
        rows = connection.execute("SELECT pair_id, rows FROM two_view_geometries WHERE rows >= ?", (min_inliers,))
        edges = {}
        for pair, count in rows:
            first, second = sorted(names[i] for i in pycolmap.pair_id_to_image_pair(pair))
            edges[(first, second)] = int(count)
        return set(names.values()), edges
    finally:
        connection.close()


def components_of(nodes: set[str], edges: set[tuple[str, str]]) -> list[set[str]]:
    """Connected components by depth-first search (no networkx: a check of its answers)."""
    neighbours: dict[str, set[str]] = {n: set() for n in nodes}
    for u, v in edges:
        neighbours[u].add(v)
        neighbours[v].add(u)
    found: list[set[str]] = []
    for start in sorted(nodes):
        if any(start in c for c in found):
            continue
        component: set[str] = set()
        stack = [start]
        while stack:
            node = stack.pop()
            if node not in component:
                component.add(node)
                stack.extend(neighbours[node] - component)
        found.append(component)
    return found


def cut_vertices_and_bridges(nodes: set[str], edges: set[tuple[str, str]]) -> tuple[list[str], list[list[str]]]:
    """By definition: the images, and the pairs, whose removal adds a component."""
    whole = len(components_of(nodes, edges))
    vertices = [n for n in sorted(nodes) if len(components_of(nodes - {n}, {e for e in edges if n not in e})) > whole]
    return vertices, [list(e) for e in sorted(edges) if len(components_of(nodes, edges - {e})) > whole]


def test_known_bridge_and_articulation_points(tmp_path: Path) -> None:
    database = build_database(tmp_path / "database.db")
    result = graph_database(database)
    s = result.summary
    assert s["n_images"] == 7 and s["n_pairs"] == 7 and s["n_isolated"] == 1
    assert s["density"] == pytest.approx(7 / 21)
    assert s["articulation_points"] == ["c.jpg", "d.jpg"]
    assert s["bridges"] == [["c.jpg", "d.jpg"]]
    assert s["n_components"] == 2 and s["component_sizes"] == [6, 1]
    assert s["fiedler_value"] == 0.0  # disconnected: g.jpg is isolated
    assert s["fiedler_value_largest_component"] == pytest.approx(laplacian_second_eigenvalue(list(EDGES)), abs=1e-8)
    assert s["median_inliers_per_pair"] == 80.0 and s["total_inliers"] == sum(EDGES.values())
    rows = {row["name"]: row for row in result.rows}
    assert rows["c.jpg"]["degree"] == 3 and rows["c.jpg"]["inliers"] == 220 and rows["c.jpg"]["articulation_point"]
    assert rows["g.jpg"]["degree"] == 0 and rows["g.jpg"]["component"] == 1
    assert any("2 components" in note for note in result.notes)


def test_min_inliers_drops_the_weak_bridge(tmp_path: Path) -> None:
    database = build_database(tmp_path / "database.db")
    s = graph_database(database, min_inliers=50).summary
    assert s["n_pairs"] == 6 and s["n_components"] == 3 and s["component_sizes"] == [3, 3, 1]
    assert s["bridges"] == [] and s["articulation_points"] == []
    assert s["fiedler_value_largest_component"] == pytest.approx(3.0)  # a triangle: K3 has lambda_2 = 3


def test_real_brighton_profile(brighton_workspace: Path) -> None:
    database = brighton_workspace / "database.db"
    before, listing = digest(database), sorted(p.name for p in brighton_workspace.iterdir())
    result = graph_database(database)
    s = result.summary
    assert s["n_images"] == 18 and s["n_components"] == 1 and s["n_isolated"] == 0
    assert 0.0 < s["density"] <= 1.0 and s["density"] == pytest.approx(s["n_pairs"] / (18 * 17 / 2))
    graph = read_match_graph(database).graph
    assert s["fiedler_value"] > 0.0
    assert s["fiedler_value"] == pytest.approx(laplacian_second_eigenvalue(list(graph.edges)), abs=1e-8)
    assert s["fiedler_value"] <= nx.node_connectivity(graph) <= min(d for _, d in graph.degree())
    assert sum(row["degree"] for row in result.rows) == 2 * s["n_pairs"]
    # Geometric verification ran when the fixture was built, on this CPU (90 pairs, median 93.5 here; a pair
    # at the 15-inlier minimum may go either way on another): the figures are checked against SQL, not kept.
    names, edges = match_edges(database, 1)
    assert s["n_pairs"] == len(edges) > 80 and s["total_inliers"] == sum(edges.values())
    assert s["median_inliers_per_pair"] == float(np.median(list(edges.values())))
    assert (s["articulation_points"], s["bridges"]) == cut_vertices_and_bridges(names, set(edges)) == ([], [])
    assert digest(database) == before
    assert sorted(p.name for p in brighton_workspace.iterdir()) == listing  # no -wal / -shm left beside it


def test_cli_writes_the_workspace_json(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    workspace = tmp_path / "ws"
    workspace.mkdir()
    build_database(workspace / "database.db")
    run = run_cli(capsys, "graph", workspace)
    assert run.code == 0, run.stderr
    document = json.loads((workspace / "holdout_graph.json").read_text())
    assert document["command"] == "graph" and document["status"] == "ok"
    assert {"schema_version", "tool", "inputs", "parameters", "summary", "images"} <= document.keys()
    assert len(document["images"]) == 7 and document["parameters"] == {"min_inliers": 1}
    assert "articulation points" in run.stdout and "c.jpg" in run.stdout
    by_path = run_cli(capsys, "graph", "--database_path", workspace / "database.db", "--min-inliers", "50",
                      "--json", "-")
    assert by_path.code == 0 and by_path.json()["summary"]["n_components"] == 3


def test_cli_bad_input(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert_one_line_error(run_cli(capsys, "graph", tmp_path / "nowhere"))
    not_sqlite = tmp_path / "fake.db"
    not_sqlite.write_text("hello")
    run = run_cli(capsys, "graph", "--database_path", not_sqlite, "--json", "-")
    assert_one_line_error(run)
    assert "not an SQLite database" in run.stderr
    assert_one_line_error(run_cli(capsys, "graph", "--database_path", not_sqlite, "--min-inliers", "0"))


def test_help_has_examples(capsys: pytest.CaptureFixture[str]) -> None:
    run = run_cli(capsys, "graph", "--help")
    assert run.code == 0 and "Examples:" in run.stdout and "--min-inliers" in run.stdout


def test_real_brighton_strong_edges_split_the_graph(brighton_workspace: Path) -> None:
    """At 400 inliers the strip falls apart; the cut vertices and bridges are exactly those of the definitions.

    Which pairs reach 400 is the fixture's own (15 here; one pair has 401 inliers, another 388), so
    the profile is checked against SQL and the definitions rather than kept. That the graph splits
    is not in doubt: six images (DJI_0018 to DJI_0023) have no pair above 165 inliers.
    """
    database = brighton_workspace / "database.db"
    s = graph_database(database, min_inliers=400).summary
    names, edges = match_edges(database, 400)
    assert s["n_pairs"] == len(edges)
    found = components_of(names, set(edges))
    assert s["component_sizes"] == sorted((len(c) for c in found), reverse=True) and len(found) > 1
    assert (s["articulation_points"], s["bridges"]) == cut_vertices_and_bridges(names, set(edges))
    largest = max(found, key=len)
    assert s["fiedler_value"] == 0.0 and s["fiedler_value_largest_component"] == pytest.approx(
        laplacian_second_eigenvalue([e for e in edges if e[0] in largest]), abs=1e-8)
