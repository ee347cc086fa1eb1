"""The affordance graph's convolutions evaluated densely: the same PyG modules and
parameters, computed as batched tensor products instead of message passing.

Every graph here is complete (graph.py), so a layer's messages are a dense (B, Nd, Ns)
pattern; PyG's sparse path pays a fixed overhead per call (index bookkeeping,
scatter, softmax over edge lists) for each of the 9 edge types of each layer, which
dominates scoring one configuration. This module reproduces PyG's GATv2Conv (1 head,
no self loops, no dropout at inference), GraphConv (mean aggregation) and
AttentionalAggregation exactly, on the PyG modules' own weights; the tests compare
both paths. Written by hand because PyG offers no dense form of these layers.

Shapes: x_src (B, Ns, F), x_dst (B, Nd, F), pos_* (B, N*, 3) m -> (B, Nd, H).
"""

import torch
from torch.nn import functional
from torch_geometric.nn import AttentionalAggregation, GATv2Conv, GraphConv


def dense_gatv2(
    conv: GATv2Conv,
    x_src: torch.Tensor,
    x_dst: torch.Tensor,
    pos_src: torch.Tensor,
    pos_dst: torch.Tensor,
    scale: float,
) -> torch.Tensor:
    """GATv2Conv on the complete bipartite graph src -> dst, edge features (if the
    conv takes them) the destination's position minus the source's, / scale."""
    if conv.heads != 1 or conv.add_self_loops or conv.res is not None:
        raise ValueError("dense_gatv2: 1 head, no self loops, no residual")
    x_l = conv.lin_l(x_src)  # (B, Ns, H): the messages
    x_r = conv.lin_r(x_dst)  # (B, Nd, H)
    e = x_r.unsqueeze(2) + x_l.unsqueeze(1)  # (B, Nd, Ns, H)
    if conv.lin_edge is not None:
        # lin_edge is linear without bias: W (p_i - p_j) = W p_i - W p_j.
        e_dst = conv.lin_edge(pos_dst / scale)
        e_src = conv.lin_edge(pos_src / scale)
        e = e + e_dst.unsqueeze(2) - e_src.unsqueeze(1)
    e = functional.leaky_relu(e, conv.negative_slope)
    alpha = torch.softmax((e * conv.att.view(1, 1, 1, -1)).sum(-1), dim=-1)
    out = alpha @ x_l
    return out + conv.bias if conv.bias is not None else out


def dense_graph_conv(
    conv: GraphConv, x_src: torch.Tensor, x_dst: torch.Tensor
) -> torch.Tensor:
    """GraphConv with mean aggregation on the complete bipartite graph src -> dst."""
    if str(conv.aggr) != "mean":
        raise ValueError(f"dense_graph_conv: mean aggregation only, got {conv.aggr}")
    mean = conv.lin_rel(x_src.mean(dim=1, keepdim=True))  # (B, 1, H), lin_rel has bias
    return mean + conv.lin_root(x_dst)


def dense_attention_pool(pool: AttentionalAggregation, x: torch.Tensor) -> torch.Tensor:
    """AttentionalAggregation over each graph's nodes: (B, N, H) -> (B, H)."""
    if pool.nn is not None:
        raise ValueError("dense_attention_pool: no feature network (nn=None) only")
    gate = torch.softmax(pool.gate_nn(x), dim=1)  # (B, N, 1)
    return (gate * x).sum(dim=1)
