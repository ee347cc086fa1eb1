"""The heterogeneous GATv2 graph of an encoded scene with everything that does not
depend on q computed once, so scoring a batch of configurations (the start
optimiser's cost, value and gradient) computes only what involves the robot nodes.

Scoring a few configurations is bound by the number of torch operations (each
costs ~10-20 us on a CPU, forward and backward), not their size, so this module
evaluates exactly the same layers as dense_graph.py (PyG's GATv2Conv, 1 head, edge
features the destination's position minus the source's, HeteroConv's sum, the
attention pooling) rearranged into fewer operations:

- GATv2's attention logit of an edge j -> i is att . leaky(W_r x_i + b_r + W_l x_j
  + b_l + W_e (p_i - p_j) / s); the position term splits into a query part
  (W_e p_i) and a key part (-W_e p_j), so a block of edges is one broadcast sum of
  a query and a key tensor, one leaky ReLU, one product with att.
- For each node type, the linear maps of all six convolutions that read it (three
  as source: messages and keys; three as destination: queries) are one matrix.
- The target and obstacle nodes, their embeddings and positions are static: their
  first-layer messages, keys and queries, the first layer's static-to-static edges
  (4 of the 9 edge types) and every static position term are computed once.
- The robot nodes' first layer is linear in their input ([one-hot link id,
  keypoint / s]): the embedding and every first-layer map of the robot nodes fold
  into one constant per link plus one (3, .) matrix applied to the keypoints.

The tests compare it with PyG's message passing on the shipped model and a random
one. Written by hand because neither PyG nor torch precomputes the static part of
a graph.

Shapes: keypoints (B, 8, 3) m, scene_index (B,) -> pooled node embeddings (B, H).
"""

import torch
from torch.nn import functional

from w2s_drake.affordance.graph import NODE_TYPES

STATIC = ("target", "obstacle")


def _attend(query, key, value, att, slope):
    """One edge type's GATv2 attention: (B, Nd, H), (B, Ns, H), (B, Ns, H) ->
    (B, Nd, H), without the conv's bias."""
    logits = functional.leaky_relu(query.unsqueeze(2) + key.unsqueeze(1), slope) @ att
    return torch.softmax(logits, dim=-1) @ value


class PrecomputedGraph:
    """The q-independent parts of ``network``'s graph for ``encoding``'s scenes.

    Built in eval mode from the network's current weights (which it copies): build a
    new one after the weights change. AffordanceNetwork.score keeps one per network
    in ``encoding.cache``.

    Raises:
        ValueError: the network is not the heterogeneous GATv2 graph with edge
            features.
    """

    def __init__(self, network, encoding):
        config = network.config
        if (config.graph, config.conv, config.edge_features) != (
            "hetero",
            "gatv2",
            True,
        ):
            raise ValueError(
                "PrecomputedGraph: the hetero GATv2 graph with edge features only, "
                f"got {config.variant()}"
            )
        with torch.no_grad():
            self._build(network, encoding, config.position_scale_m)

    def _build(self, network, encoding, scale: float) -> None:
        H = network.config.hidden
        self.H, self.scale = H, scale
        layers = [
            {et[0::2]: conv for et, conv in layer.convs.items()}
            for layer in network.convs
        ]
        conv0 = layers[0][("target", "target")]
        self.slope = conv0.negative_slope
        for layer in layers:
            for conv in layer.values():
                if conv.heads != 1 or conv.add_self_loops or conv.res is not None:
                    raise ValueError("PrecomputedGraph: 1 head, no self loops")
        # Per layer and node type t, columns [messages to d | queries from s] of
        # the six convs that read t: (F, 6H), (6H,); the position term (3, 6H):
        # [-W_e of (t, d) | +W_e of (s, t)] (keys take -W_e p_j, queries +W_e p_i).
        self.att = [
            {k: c.att.reshape(H).clone() for k, c in layer.items()} for layer in layers
        ]
        maps = []
        for layer in layers:
            per_type = {}
            for t in NODE_TYPES:
                out = [layer[(t, d)] for d in NODE_TYPES]
                into = [layer[(s, t)] for s in NODE_TYPES]
                weight = torch.cat(
                    [c.lin_l.weight for c in out] + [c.lin_r.weight for c in into]
                ).T
                bias = torch.cat(
                    [c.lin_l.bias for c in out] + [c.lin_r.bias for c in into]
                )
                position = torch.cat(
                    [-c.lin_edge.weight for c in out]
                    + [c.lin_edge.weight for c in into]
                ).T
                per_type[t] = (weight.clone(), bias.clone(), position.clone())
            maps.append(per_type)
        # Summed conv biases into each destination type, per layer (HeteroConv sums).
        bias_into = [
            {d: sum(layer[(s, d)].bias for s in NODE_TYPES) for d in NODE_TYPES}
            for layer in layers
        ]
        self.bias_into_robot = [b["robot"].clone() for b in bias_into]
        self.bias_into_2 = {d: bias_into[1][d].clone() for d in NODE_TYPES}
        self.maps_2 = {t: maps[1][t][:2] for t in NODE_TYPES}

        # The static nodes: (S, N, 10H) = [message to robot | key to robot | query
        # from robot | first-layer sum of static messages and biases | layer-2
        # position term (6H)].
        pos = {"target": encoding.target_pos, "obstacle": encoding.obstacle_pos}
        sa = {"target": encoding.target_x, "obstacle": encoding.obstacle_x}
        x = {
            t: network.embed[t](torch.cat([sa[t], pos[t] / scale], -1)) for t in STATIC
        }
        first = {}  # t -> (values (S, N, 3H), keys|queries (S, N, 6H))
        for t in STATIC:
            weight, bias, position = maps[0][t]
            y = x[t] @ weight + bias
            first[t] = (y[..., : 3 * H], y + pos[t] / scale @ position)
        self.static = {}
        robot = NODE_TYPES.index("robot")
        for t in STATIC:
            i = NODE_TYPES.index(t)
            values, attention = first[t]
            messages = bias_into[0][t] + sum(
                _attend(
                    first[t][1][..., (3 + NODE_TYPES.index(s)) * H :][..., :H],
                    first[s][1][..., i * H : (i + 1) * H],
                    first[s][0][..., i * H : (i + 1) * H],
                    self.att[0][(s, t)],
                    self.slope,
                )
                for s in STATIC
            )
            self.static[t] = torch.cat(
                [
                    values[..., robot * H : (robot + 1) * H],
                    attention[..., robot * H : (robot + 1) * H],
                    attention[..., (3 + robot) * H : (4 + robot) * H],
                    messages,
                    pos[t] / scale @ maps[1][t][2],
                ],
                -1,
            ).contiguous()

        # The robot nodes' first layer and second-layer position term:
        # constant (8, 15H) + keypoint / s (3, 15H), columns [messages (3H) |
        # keys|queries (6H) | layer-2 position term (6H)].
        embed = network.embed["robot"]
        n_links = network.link_one_hot.shape[0]
        w_link, w_pos = embed.weight[:, :n_links].T, embed.weight[:, n_links:].T
        weight, bias, position = maps[0]["robot"]
        link = (network.link_one_hot @ w_link + embed.bias) @ weight + bias
        per_position = w_pos @ weight
        self.robot_constant = torch.cat(
            [link[:, : 3 * H], link, link.new_zeros(n_links, 6 * H)], -1
        )
        self.robot_per_position = torch.cat(
            [per_position[:, : 3 * H], per_position + position, maps[1]["robot"][2]],
            -1,
        ).contiguous()
        self.gate_weight = network.pool.gate_nn.weight.reshape(-1, 1).clone()
        self.gate_bias = network.pool.gate_nn.bias.clone()

    def __call__(self, keypoints: torch.Tensor, scene_index: torch.Tensor):
        """Pooled node embeddings (B, H) of configurations with robot keypoints
        ``keypoints`` (B, 8, 3) m in the scenes ``scene_index`` (B,)."""
        H, slope = self.H, self.slope
        att1, att2 = self.att
        n = len(NODE_TYPES)
        # Column blocks by split (one backward node per tensor; slicing makes one
        # zero-filled copy per slice in the backward pass).
        # Static: [message to robot, key to robot, query from robot, layer-1 sum,
        # layer-2 position term (6 blocks)].
        static = {
            t: self.static[t][scene_index].split([H] * 4 + [6 * H], -1) for t in STATIC
        }
        # Robot: [messages (3), keys (3), queries (3), layer-2 position term (6H)].
        robot = keypoints / self.scale @ self.robot_per_position + self.robot_constant
        r = robot.split([H] * 3 * n + [6 * H], -1)
        r_messages, r_keys, r_queries = r[:n], r[n : 2 * n], r[2 * n : 3 * n]
        robot_index = NODE_TYPES.index("robot")
        # Layer 1: into the robot from every type; into the static types from the
        # robot (their static-to-static part is in the layer-1 sum).
        value = {t: static[t][0] for t in STATIC}
        key = {t: static[t][1] for t in STATIC}
        value["robot"] = r_messages[robot_index]
        key["robot"] = r_keys[robot_index]
        x = {}
        into_robot = self.bias_into_robot[0]
        for i, s in enumerate(NODE_TYPES):
            into_robot = into_robot + _attend(
                r_queries[i], key[s], value[s], att1[(s, "robot")], slope
            )
        x["robot"] = torch.relu(into_robot)
        for t in STATIC:
            i = NODE_TYPES.index(t)
            from_robot = _attend(
                static[t][2], r_keys[i], r_messages[i], att1[("robot", t)], slope
            )
            x[t] = torch.relu(static[t][3] + from_robot)
        # Layer 2: every edge type; per type [messages (3), keys (3), queries (3)].
        values, attention = {}, {}
        for t in NODE_TYPES:
            weight, bias = self.maps_2[t]
            y = x[t] @ weight + bias
            term = r[-1] if t == "robot" else static[t][4]
            values[t] = y.split(H, -1)[:n]
            attention[t] = (y + term).split(H, -1)
        out = []
        for j, d in enumerate(NODE_TYPES):
            total = self.bias_into_2[d]
            for i, s in enumerate(NODE_TYPES):
                total = total + _attend(
                    attention[d][n + i],
                    attention[s][j],
                    values[s][j],
                    att2[(s, d)],
                    slope,
                )
            out.append(torch.relu(total))
        nodes = torch.cat(out, 1)  # (B, N, H)
        gate = torch.softmax(nodes @ self.gate_weight + self.gate_bias, dim=1)
        return (gate.transpose(1, 2) @ nodes).squeeze(1)
