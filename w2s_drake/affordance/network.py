"""The affordance network (shared/paper/ §2.1): separate PointNet++ Set Abstraction
stacks coarsen the target and obstacle clouds; with the robot's 8 keypoints they form
a fully connected heterogeneous graph with relative-position edge features; two GATv2
layers (PyG ``HeteroConv``), global attention pooling, a logit (sigmoid: the score).

A scene is encoded once (``encode_scene``: the SA features do not depend on q), and
any batch of configurations is scored against encodings (``score``): only the robot
nodes and the edges' relative positions change with q, and d logit / d q is
autograd's through the torch forward kinematics (kinematics.py). In eval mode the
heterogeneous GATv2 graph is scored by precomputed_graph.py: everything that does not
depend on q computed once per encoding (the same result, fewer torch operations).

The ablations of the seed's §4.3 are switches of one config: ``graph="homogeneous"``
(one node type, one edge type), ``edge_features=False``, ``graph="none"`` (the SA
stacks' pooled features and q through an MLP), ``conv="gcn"``. PyG's GCNConv takes
square adjacencies only, not the bipartite edge types between node types, so the GCN
variant uses PyG's GraphConv with mean aggregation there (a non-attentional graph
convolution; no edge features).

Node features: target and obstacle nodes carry their SA features and their position
(/ position_scale_m); robot nodes a one-hot link id and their position. An empty
obstacle cloud (nothing seen) is given as one point 3 m below the table, repeated:
the network sees "nothing near" instead of a missing node type.
"""

import dataclasses as dc

import numpy as np
import torch
from torch import nn
from torch_geometric.nn import AttentionalAggregation, GATv2Conv, GraphConv, HeteroConv

from w2s_drake.affordance.dense_graph import (
    dense_attention_pool,
    dense_gatv2,
    dense_graph_conv,
)
from w2s_drake.affordance.graph import (
    EDGE_TYPES,
    NODE_TYPES,
    complete_edges,
    hetero_edges,
    relative_positions,
)
from w2s_drake.affordance.kinematics import PandaKeypoints
from w2s_drake.affordance.precomputed_graph import PrecomputedGraph
from w2s_drake.learning.pointnet2 import (
    SamplingIndices,
    SetAbstraction,
    SetAbstractionConfig,
)
from w2s_drake.robot import panda

PRESET_NAMES = ("cpu", "paper")
GRAPHS = ("hetero", "homogeneous", "none")
CONVS = ("gatv2", "gcn")
# Where an empty obstacle cloud is put, m (world frame).
NO_OBSTACLE_W = (0.0, 0.0, -3.0)


def _sa(centres, radius, k, widths) -> SetAbstractionConfig:
    return SetAbstractionConfig(centres, radius, k, list(widths))


def sa_stacks(preset: str) -> dict[str, SetAbstractionConfig]:
    """The SA stacks of a preset: target_sa1/2 and obstacle_sa1/2, defined once here
    for the affordance network and every model that loads its SA weights (the
    generative baseline's scene encoder)."""
    if preset == "cpu":
        return dict(
            target_sa1=_sa(64, 0.03, 16, [32, 32, 64]),
            target_sa2=_sa(16, 0.08, 16, [64, 64, 128]),
            obstacle_sa1=_sa(128, 0.05, 16, [32, 32, 64]),
            obstacle_sa2=_sa(32, 0.15, 16, [64, 64, 128]),
        )
    if preset == "paper":
        return dict(
            target_sa1=_sa(128, 0.03, 32, [64, 64, 128]),
            target_sa2=_sa(16, 0.08, 32, [128, 192, 256]),
            obstacle_sa1=_sa(256, 0.05, 32, [64, 64, 128]),
            obstacle_sa2=_sa(32, 0.15, 32, [128, 192, 256]),
        )
    raise ValueError(f"unknown preset {preset!r}; known: {PRESET_NAMES}")


@dc.dataclass
class AffordanceNetworkConfig:
    """Sizes and variant of the affordance network. Round-trips through YAML."""

    # Preset this config came from ("cpu", "paper" or "custom").
    preset: str = "cpu"
    # Cloud sizes the network takes (the scene observation's).
    target_points: int = 512
    obstacle_points: int = 1024
    # Two SA layers per cloud; the second's centres are the graph's nodes (~3 %).
    target_sa1: SetAbstractionConfig = dc.field(
        default_factory=lambda: sa_stacks("cpu")["target_sa1"]
    )
    target_sa2: SetAbstractionConfig = dc.field(
        default_factory=lambda: sa_stacks("cpu")["target_sa2"]
    )
    obstacle_sa1: SetAbstractionConfig = dc.field(
        default_factory=lambda: sa_stacks("cpu")["obstacle_sa1"]
    )
    obstacle_sa2: SetAbstractionConfig = dc.field(
        default_factory=lambda: sa_stacks("cpu")["obstacle_sa2"]
    )
    # Node embedding width (the GATv2 layers' output, 1 head).
    hidden: int = 64
    # Variant: "gatv2" | "gcn"; "hetero" | "homogeneous" | "none"; edge features.
    conv: str = "gatv2"
    graph: str = "hetero"
    edge_features: bool = True
    # Positions are divided by this before the network, m.
    position_scale_m: float = 0.1

    def __post_init__(self):
        if self.preset not in (*PRESET_NAMES, "custom"):
            raise ValueError(f"AffordanceNetworkConfig.preset: {self.preset!r} unknown")
        if self.conv not in CONVS:
            raise ValueError(f"AffordanceNetworkConfig.conv: {self.conv!r} not {CONVS}")
        if self.graph not in GRAPHS:
            raise ValueError(
                f"AffordanceNetworkConfig.graph: {self.graph!r} not in {GRAPHS}"
            )
        for cloud in ("target", "obstacle"):
            sa1, sa2 = getattr(self, f"{cloud}_sa1"), getattr(self, f"{cloud}_sa2")
            points = getattr(self, f"{cloud}_points")
            if not sa2.centres <= sa1.centres <= points:
                raise ValueError(
                    f"AffordanceNetworkConfig.{cloud}: need sa2.centres <= sa1.centres"
                    f" <= {cloud}_points, got {sa2.centres}, {sa1.centres}, {points}"
                )
        if self.hidden < 1 or self.position_scale_m <= 0:
            raise ValueError("AffordanceNetworkConfig: hidden >= 1, scale > 0")

    def variant(self) -> str:
        """A short name of the variant ("hetero-gatv2", "hetero-gatv2-noedge", ...)."""
        if self.graph == "none":
            return "no-graph"
        name = f"{self.graph}-{self.conv}"
        uses_edges = self.conv == "gatv2" and self.edge_features
        return name if uses_edges else f"{name}-noedge"


def affordance_preset(name: str, **variant) -> AffordanceNetworkConfig:
    """``cpu`` (default; narrow, for training on 2 cores) or ``paper`` (the seed's
    256-d SA features and GATv2 layers, ~3.5M parameters), with variant switches."""
    if name == "cpu":
        return AffordanceNetworkConfig(**variant)
    if name == "paper":
        return AffordanceNetworkConfig(
            preset="paper",
            **sa_stacks("paper"),
            hidden=256,
            **variant,
        )
    raise ValueError(f"unknown preset {name!r}; known: {PRESET_NAMES}")


@dc.dataclass
class SceneEncoding:
    """SA features and positions of S scenes' coarsened clouds.

    Shapes: target_x (S, Mt, Ft), target_pos (S, Mt, 3) m; obstacle_* likewise.
    """

    target_x: torch.Tensor
    target_pos: torch.Tensor
    obstacle_x: torch.Tensor
    obstacle_pos: torch.Tensor
    # What scoring computes once per encoding in eval mode (the graph's parts that
    # do not depend on q); filled by AffordanceNetwork.score.
    cache: dict = dc.field(default_factory=dict, repr=False, compare=False)

    def detach(self) -> "SceneEncoding":
        return SceneEncoding(
            self.target_x.detach(),
            self.target_pos.detach(),
            self.obstacle_x.detach(),
            self.obstacle_pos.detach(),
        )


def _conv(config: AffordanceNetworkConfig) -> nn.Module:
    h = config.hidden
    if config.conv == "gcn":
        return GraphConv(h, h, aggr="mean")
    edge_dim = 3 if config.edge_features else None
    return GATv2Conv(h, h, heads=1, edge_dim=edge_dim, add_self_loops=False)


def _head(width_in: int, hidden: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(width_in, hidden), nn.ReLU(), nn.Linear(hidden, 1))


class AffordanceNetwork(nn.Module):
    """Scores robot configurations for scenes; see the module docstring.

    Shapes:
        encode_scene: target_W (S, Nt, 3), obstacles_W (S, No, 3) m, their
            SamplingIndices with leading axis S -> SceneEncoding.
        score: encoding of S scenes, q (B, 7) rad, scene_index (B,) long in [0, S)
            -> logits (B,).
    """

    def __init__(self, config: AffordanceNetworkConfig):
        super().__init__()
        self.config = config
        scale = config.position_scale_m
        self.keypoints = PandaKeypoints()
        self.target_sa = nn.ModuleList(
            [
                SetAbstraction(0, config.target_sa1, scale),
                SetAbstraction(config.target_sa1.widths[-1], config.target_sa2, scale),
            ]
        )
        self.obstacle_sa = nn.ModuleList(
            [
                SetAbstraction(0, config.obstacle_sa1, scale),
                SetAbstraction(
                    config.obstacle_sa1.widths[-1], config.obstacle_sa2, scale
                ),
            ]
        )
        f_t, f_o = config.target_sa2.widths[-1], config.obstacle_sa2.widths[-1]
        n_links = len(panda.KEYPOINT_LINKS)
        self.register_buffer("link_one_hot", torch.eye(n_links))
        self.register_buffer(
            "q_lower", torch.as_tensor(panda.Q_LOWER, dtype=torch.float32)
        )
        self.register_buffer(
            "q_upper", torch.as_tensor(panda.Q_UPPER, dtype=torch.float32)
        )
        h = config.hidden
        if config.graph == "none":
            self.head = _head(f_t + f_o + 7, h)
            return
        if config.graph == "hetero":
            widths = {"target": f_t + 3, "obstacle": f_o + 3, "robot": n_links + 3}
            self.embed = nn.ModuleDict({t: nn.Linear(w, h) for t, w in widths.items()})
            self.convs = nn.ModuleList(
                [
                    HeteroConv({et: _conv(config) for et in EDGE_TYPES}, aggr="sum")
                    for _ in range(2)
                ]
            )
        else:
            # One node type: [SA features (zero-padded) | one-hot link | position].
            self._f_max = max(f_t, f_o)
            self.embed = nn.Linear(self._f_max + n_links + 3, h)
            self.convs = nn.ModuleList([_conv(config) for _ in range(2)])
        self.pool = AttentionalAggregation(gate_nn=nn.Linear(h, 1))
        self.head = _head(h, h)

    # --- the scene ------------------------------------------------------------------
    def encode_scene(
        self,
        target_W: torch.Tensor,
        obstacles_W: torch.Tensor,
        target_sampling: SamplingIndices,
        obstacle_sampling: SamplingIndices,
    ) -> SceneEncoding:
        scale = self.config.position_scale_m

        def encode(stack, points, s):
            x, pos = stack[0](None, points / scale, s.centres1, s.groups1)
            x, pos = stack[1](x, pos, s.centres2, s.groups2)
            return x, pos * scale

        tx, tpos = encode(self.target_sa, target_W, target_sampling)
        ox, opos = encode(self.obstacle_sa, obstacles_W, obstacle_sampling)
        return SceneEncoding(tx, tpos, ox, opos)

    # --- configurations -----------------------------------------------------------
    def score(
        self,
        encoding: SceneEncoding,
        q: torch.Tensor,
        scene_index: torch.Tensor,
        *,
        dense: bool = True,
    ) -> torch.Tensor:
        """Logits of configurations q against encoded scenes. ``dense`` evaluates the
        graph layers as batched tensor products (dense_graph.py, the same modules
        and result); ``dense=False`` runs PyG's message passing."""
        config = self.config
        B = q.shape[0]
        if self._precomputable() and dense and not self.training:
            # Eval mode: the q-independent parts once per encoding (exactly).
            key = ("precomputed_graph", id(self))
            if key not in encoding.cache:
                encoding.cache[key] = PrecomputedGraph(self, encoding)
            pooled = encoding.cache[key](self.keypoints(q), scene_index)
            return self.head(pooled).squeeze(-1)
        tx, tpos = encoding.target_x[scene_index], encoding.target_pos[scene_index]
        ox, opos = encoding.obstacle_x[scene_index], encoding.obstacle_pos[scene_index]
        if config.graph == "none":
            q_unit = 2 * (q - self.q_lower) / (self.q_upper - self.q_lower) - 1
            pooled = torch.cat([tx.amax(1), ox.amax(1), q_unit], -1)
            return self.head(pooled).squeeze(-1)
        kp = self.keypoints(q)  # (B, 8, 3)
        one_hot = self.link_one_hot.expand(B, -1, -1)
        scale = config.position_scale_m
        if config.graph == "hetero" and dense and not self.training:
            static = self._static_parts(encoding, scale)
            static = {k: v[scene_index] for k, v in static.items()}
            x = self._hetero_dense(tx, tpos, ox, opos, kp, one_hot, scale, static)
        elif config.graph == "hetero":
            hetero = self._hetero_dense if dense else self._hetero
            x = hetero(tx, tpos, ox, opos, kp, one_hot, scale)
        else:
            homogeneous = self._homogeneous_dense if dense else self._homogeneous
            x = homogeneous(tx, tpos, ox, opos, kp, one_hot, scale)
        return self.head(x).squeeze(-1)

    def _precomputable(self) -> bool:
        c = self.config
        return (c.graph, c.conv, c.edge_features) == ("hetero", "gatv2", True)

    def _hetero(self, tx, tpos, ox, opos, kp, one_hot, scale) -> torch.Tensor:
        B = kp.shape[0]
        feats = {
            "target": torch.cat([tx, tpos / scale], -1),
            "obstacle": torch.cat([ox, opos / scale], -1),
            "robot": torch.cat([one_hot, kp / scale], -1),
        }
        pos = {"target": tpos, "obstacle": opos, "robot": kp}
        counts = {t: feats[t].shape[1] for t in NODE_TYPES}
        x = {t: self.embed[t](f.reshape(B * counts[t], -1)) for t, f in feats.items()}
        pos = {t: p.reshape(B * counts[t], 3) for t, p in pos.items()}
        edges = hetero_edges(counts, B)
        kwargs = {}
        if self.config.conv == "gatv2" and self.config.edge_features:
            kwargs["edge_attr_dict"] = relative_positions(pos, edges, scale)
        for conv in self.convs:
            x = {t: torch.relu(v) for t, v in conv(x, edges, **kwargs).items()}
        nodes = torch.cat([x[t] for t in NODE_TYPES])
        graph = torch.cat(
            [torch.arange(B).repeat_interleave(counts[t]) for t in NODE_TYPES]
        )
        return self.pool(nodes, index=graph, dim_size=B)

    def _dense_conv(self, conv, x_src, x_dst, pos_src, pos_dst, scale):
        if self.config.conv == "gcn":
            return dense_graph_conv(conv, x_src, x_dst)
        return dense_gatv2(conv, x_src, x_dst, pos_src, pos_dst, scale)

    @torch.no_grad()
    def _static_parts(self, encoding: SceneEncoding, scale: float) -> dict:
        """Per encoded scene (S, ...): the target and obstacle nodes' embeddings and
        the first layer's messages among them, which do not depend on q (4 of the 9
        edge types). Kept in ``encoding.cache`` for this network, eval mode only;
        used by the variants without GATv2 edge features (the main variant's is
        PrecomputedGraph)."""
        key = ("hetero_static", id(self))
        if key not in encoding.cache:
            tpos, opos = encoding.target_pos, encoding.obstacle_pos
            x = {
                "target": self.embed["target"](
                    torch.cat([encoding.target_x, tpos / scale], -1)
                ),
                "obstacle": self.embed["obstacle"](
                    torch.cat([encoding.obstacle_x, opos / scale], -1)
                ),
            }
            pos = {"target": tpos, "obstacle": opos}
            parts = {"x_target": x["target"], "x_obstacle": x["obstacle"]}
            layer = self.convs[0]
            for d in ("target", "obstacle"):
                parts[f"m_{d}"] = sum(
                    self._dense_conv(
                        layer.convs[(s, "to", d)], x[s], x[d], pos[s], pos[d], scale
                    )
                    for s in ("target", "obstacle")
                )
            encoding.cache[key] = parts
        return encoding.cache[key]

    def _hetero_dense(
        self, tx, tpos, ox, opos, kp, one_hot, scale, static=None
    ) -> torch.Tensor:
        """The heterogeneous graph, densely; with ``static`` (``_static_parts``
        indexed per configuration) the q-independent parts are not recomputed."""
        pos = {"target": tpos, "obstacle": opos, "robot": kp}
        robot = self.embed["robot"](torch.cat([one_hot, kp / scale], -1))
        if static is None:
            x = {
                "target": self.embed["target"](torch.cat([tx, tpos / scale], -1)),
                "obstacle": self.embed["obstacle"](torch.cat([ox, opos / scale], -1)),
                "robot": robot,
            }
        else:
            x = {
                "target": static["x_target"],
                "obstacle": static["x_obstacle"],
                "robot": robot,
            }
        for i, layer in enumerate(self.convs):
            out = dict.fromkeys(NODE_TYPES, 0.0)
            if static is not None and i == 0:
                out["target"], out["obstacle"] = (
                    static["m_target"],
                    static["m_obstacle"],
                )
            for s, r, d in EDGE_TYPES:
                if static is not None and i == 0 and "robot" not in (s, d):
                    continue  # cached
                conv = layer.convs[(s, r, d)]
                out[d] = out[d] + self._dense_conv(
                    conv, x[s], x[d], pos[s], pos[d], scale
                )
            x = {t: torch.relu(v) for t, v in out.items()}
        nodes = torch.cat([x[t] for t in NODE_TYPES], 1)
        return dense_attention_pool(self.pool, nodes)

    def _homogeneous_nodes(self, tx, tpos, ox, opos, kp, one_hot, scale):
        """One node type: (B, M, F) features and (B, M, 3) positions."""
        B, n_links = kp.shape[0], one_hot.shape[-1]

        def node(feat, pos, link):
            pad = self._f_max - feat.shape[-1]
            parts = [nn.functional.pad(feat, (0, pad)), link, pos / scale]
            return torch.cat(parts, -1)

        zeros = kp.new_zeros
        x = torch.cat(
            [
                node(tx, tpos, zeros(B, tx.shape[1], n_links)),
                node(ox, opos, zeros(B, ox.shape[1], n_links)),
                node(zeros(B, n_links, 0), kp, one_hot),
            ],
            1,
        )
        return x, torch.cat([tpos, opos, kp], 1)

    def _homogeneous_dense(self, tx, tpos, ox, opos, kp, one_hot, scale):
        x, pos = self._homogeneous_nodes(tx, tpos, ox, opos, kp, one_hot, scale)
        x = self.embed(x)
        for conv in self.convs:
            x = torch.relu(self._dense_conv(conv, x, x, pos, pos, scale))
        return dense_attention_pool(self.pool, x)

    def _homogeneous(self, tx, tpos, ox, opos, kp, one_hot, scale) -> torch.Tensor:
        B = kp.shape[0]
        x, pos = self._homogeneous_nodes(tx, tpos, ox, opos, kp, one_hot, scale)
        M = x.shape[1]
        x, pos = self.embed(x.reshape(B * M, -1)), pos.reshape(B * M, 3)
        edges = complete_edges(M, M, B)
        kwargs = {}
        if self.config.conv == "gatv2" and self.config.edge_features:
            kwargs["edge_attr"] = (pos[edges[1]] - pos[edges[0]]) / scale
        for conv in self.convs:
            x = torch.relu(conv(x, edges, **kwargs))
        return self.pool(x, index=torch.arange(B).repeat_interleave(M), dim_size=B)


def empty_obstacles(n: int) -> np.ndarray:
    """The stand-in for an obstacle cloud of which nothing was seen: (n, 3)."""
    return np.tile(np.asarray(NO_OBSTACLE_W, np.float32), (n, 1))
