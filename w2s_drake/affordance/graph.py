"""The affordance graph's structure: node types, the fully connected edge pattern of a
batch of graphs, and relative-position edge features.

Every graph has the same node counts (clouds have fixed sizes, so the coarsened target
and obstacle nodes are fixed too) and the robot's 8 keypoints; every ordered pair of
node types is an edge type, and inside a graph every node of the source type sends to
every node of the destination type (a node to itself too, for same-type edges). So a
batch's edge indices are one graph's pattern repeated with node offsets; they depend
only on the counts and the batch size, and are cached.
"""

from __future__ import annotations

import functools

import torch

NODE_TYPES = ("target", "obstacle", "robot")
#: Every ordered pair of node types, as PyG edge types (src, relation, dst).
EDGE_TYPES = tuple((s, "to", d) for s in NODE_TYPES for d in NODE_TYPES)


@functools.lru_cache(maxsize=64)
def complete_edges(n_src: int, n_dst: int, graphs: int) -> torch.Tensor:
    """Edge index (2, graphs * n_src * n_dst): in each graph, every source node to
    every destination node; graph g's nodes are g * n + (0..n-1)."""
    src = torch.arange(n_src).repeat_interleave(n_dst)
    dst = torch.arange(n_dst).repeat(n_src)
    g = torch.arange(graphs).repeat_interleave(n_src * n_dst)
    return torch.stack([src.repeat(graphs) + g * n_src, dst.repeat(graphs) + g * n_dst])


def hetero_edges(counts: dict[str, int], graphs: int) -> dict[tuple, torch.Tensor]:
    """The edge index of every edge type for ``graphs`` graphs with ``counts`` nodes
    of each type per graph."""
    return {
        (s, r, d): complete_edges(counts[s], counts[d], graphs)
        for (s, r, d) in EDGE_TYPES
    }


def relative_positions(
    pos: dict[str, torch.Tensor], edges: dict[tuple, torch.Tensor], scale: float
) -> dict[tuple, torch.Tensor]:
    """Edge features: the destination's position minus the source's, / scale.

    Shapes:
        pos[type]: (graphs * n_type, 3) m -> edge features (E, 3).
    """
    return {
        (s, r, d): (pos[d][e[1]] - pos[s][e[0]]) / scale
        for (s, r, d), e in edges.items()
    }
