"""The match-graph profile of a COLMAP database (networkx).

Nodes are the database's images (isolated ones included); an edge joins two images
whose verified two-view geometry has at least ``min_inliers`` inlier matches, weighted
by that count. The profile is the paper's: density, the Fiedler value (algebraic
connectivity of the unweighted Laplacian; 0 for a disconnected graph, so the largest
component's is reported too), articulation points, bridges, and the median verified
matches per pair, with the connected components. Topology is not a failure predictor by
itself: in the paper the densest graph was the one that fragmented.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from colmap_holdout.db.graph_queries import pair_inlier_counts
from colmap_holdout.db.schema import read_colmap_database
from colmap_holdout.db.tables import image_ids_by_name
from colmap_holdout.errors import BadInputError
from colmap_holdout.io.result import STATUS_OK, Result

if TYPE_CHECKING:
    import networkx as nx

DEFAULT_MIN_INLIERS = 1
#: Tolerance of networkx's eigen-solver for the Fiedler value.
FIEDLER_TOL = 1e-10


@dataclass(frozen=True)
class MatchGraph:
    """The graph, and the pairs that name an image id the images table does not have."""

    graph: nx.Graph
    min_inliers: int
    n_dangling_pairs: int


def read_match_graph(database: Path, min_inliers: int = DEFAULT_MIN_INLIERS) -> MatchGraph:
    """Build the match graph of a database (opened read-only)."""
    import networkx as nx  # imported here: 0.1 s that no other command pays

    if min_inliers < 1:
        raise BadInputError(f"--min-inliers must be at least 1 (got {min_inliers})")
    with read_colmap_database(database) as connection:
        ids = image_ids_by_name(connection)
        pairs = list(pair_inlier_counts(connection, min_inliers))
    if not ids:
        raise BadInputError(f"the database has no images: {database}")
    names = {image_id: name for name, image_id in ids.items()}
    graph = nx.Graph()
    for name in sorted(ids):
        graph.add_node(name, image_id=ids[name])
    dangling = 0
    for first, second, inliers in pairs:
        if first not in names or second not in names:
            dangling += 1
            continue
        graph.add_edge(names[first], names[second], inliers=inliers)
    return MatchGraph(graph, min_inliers, dangling)


def fiedler_value(graph: nx.Graph) -> float | None:
    """Algebraic connectivity of the unweighted graph (0 when disconnected; None below 2 nodes)."""
    import networkx as nx

    if graph.number_of_nodes() < 2:
        return None
    if not nx.is_connected(graph):
        return 0.0
    return float(nx.algebraic_connectivity(graph, weight=None, method="tracemin_lu", tol=FIEDLER_TOL, seed=0))


def components(graph: nx.Graph) -> list[list[str]]:
    """Connected components, largest first (ties: by first name), names sorted in each."""
    import networkx as nx

    return sorted((sorted(c) for c in nx.connected_components(graph)), key=lambda c: (-len(c), c[0]))


def profile(match_graph: MatchGraph) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The summary and the per-image rows of a match graph."""
    import networkx as nx

    graph = match_graph.graph
    parts = components(graph)
    component_of = {name: index for index, part in enumerate(parts) for name in part}
    largest = graph.subgraph(parts[0])
    articulation = sorted(nx.articulation_points(graph))
    bridges = sorted(tuple(sorted(edge)) for edge in nx.bridges(graph))
    inliers = np.array([d["inliers"] for _, _, d in graph.edges(data=True)], dtype=np.float64)
    degrees = np.array([d for _, d in graph.degree()], dtype=np.float64)
    summary: dict[str, Any] = {
        "n_images": graph.number_of_nodes(), "n_pairs": graph.number_of_edges(),
        "n_isolated": int((degrees == 0).sum()), "density": float(nx.density(graph)),
        "fiedler_value": fiedler_value(graph), "fiedler_value_largest_component": fiedler_value(largest),
        "n_components": len(parts), "component_sizes": [len(p) for p in parts],
        "largest_component_size": len(parts[0]),
        "n_articulation_points": len(articulation), "articulation_points": articulation,
        "n_bridges": len(bridges), "bridges": [list(b) for b in bridges],
        "median_inliers_per_pair": float(np.median(inliers)) if inliers.size else None,
        "mean_inliers_per_pair": float(inliers.mean()) if inliers.size else None,
        "total_inliers": int(inliers.sum()), "mean_degree": float(degrees.mean()),
        "median_degree": float(np.median(degrees)), "n_dangling_pairs": match_graph.n_dangling_pairs,
    }
    cut = set(articulation)
    rows = [{"name": name, "image_id": int(graph.nodes[name]["image_id"]), "degree": int(graph.degree(name)),
             "inliers": int(graph.degree(name, weight="inliers")), "component": component_of[name],
             "articulation_point": name in cut} for name in sorted(graph.nodes)]
    return summary, rows


def graph_database(database: Path, min_inliers: int = DEFAULT_MIN_INLIERS,
                   inputs: dict[str, Any] | None = None) -> Result:
    """The ``graph`` result of a database."""
    match_graph = read_match_graph(database, min_inliers)
    summary, rows = profile(match_graph)
    notes = []
    if summary["n_pairs"] == 0:
        notes.append(f"no two-view geometry has >= {min_inliers} inliers: the graph has no edges")
    if summary["n_components"] > 1:
        notes.append(f"the match graph has {summary['n_components']} components: one model cannot hold every image")
    if match_graph.n_dangling_pairs:
        notes.append(f"{match_graph.n_dangling_pairs} pair(s) name an image id missing from the images table")
    return Result(command="graph", inputs=inputs or {"database": str(database)},
                  parameters={"min_inliers": min_inliers}, status=STATUS_OK, summary=summary, rows_key="images",
                  rows=rows, notes=notes)
