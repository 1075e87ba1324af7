"""Graph value networks: RGL (relational graph learning) and G-GCNRL (attention-weighted graph convolution).

Both read the shared robot-centric rows `(B, N, 13)` (robot part first, see
`aemcarl.models.transform`) and put the robot at node 0. `RGLValue(robot_dim=9, human_dim=5)`
reads RGL's own world-frame rows instead (policy `rgl_linear_world`), to compare the two inputs.

References: Chen et al., "Relational Graph Learning for Crowd Navigation" (IROS 2020); Liu et al.,
"Robot Navigation in Crowds via Deep Reinforcement Learning with Modeling of Spatial and Temporal
Relations" / "...Graph Convolutional Networks with Attention Learned from Human Gaze" (RA-L 2020):
G-GCNRL learned its attention from gaze data, which does not exist here; ours learns it end to end.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

from aemcarl.models.base import AttentionNetwork, HumanPredicting
from aemcarl.models.common import mlp
from aemcarl.models.rows import HUMAN_DIM, ROBOT_DIM


def graph_nodes(rows: torch.Tensor, mask: torch.Tensor | None, robot_dim: int = ROBOT_DIM,
                human_dim: int = HUMAN_DIM) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Robot features (B, robot_dim), human features (B, N, human_dim) and a node mask (B, N + 1).

    The robot node is never padded.
    """
    robot = rows[:, 0, :robot_dim]
    humans = rows[..., robot_dim : robot_dim + human_dim]
    if mask is None:
        mask = torch.zeros(rows.shape[:2], dtype=torch.bool, device=rows.device)
    return robot, humans, torch.cat([torch.zeros_like(mask[:, :1]), mask], dim=1)


def masked_adjacency(scores: torch.Tensor, node_mask: torch.Tensor) -> torch.Tensor:
    """Row-softmax of (B, M, M) scores over the real nodes (padded columns get weight 0)."""
    scores = scores.masked_fill(node_mask[:, None, :], float("-inf"))
    return torch.softmax(scores, dim=-1)


class RelationalGraph(nn.Module):
    """RGL's graph model alone: node embeddings, embedded-Gaussian relation, GCN layers with skips.

    Shape:
        rows (B, N, 13), mask (B, N) -> node features (B, N + 1, width), robot node first.
    """

    def __init__(self, embed_dims: Sequence[int] = (64, 32), layers: int = 2, robot_dim: int = ROBOT_DIM,
                 human_dim: int = HUMAN_DIM) -> None:
        super().__init__()
        width = embed_dims[-1]
        self.dims = (robot_dim, human_dim)
        self.robot_embed = mlp(robot_dim, embed_dims, last_relu=True)
        self.human_embed = mlp(human_dim, embed_dims, last_relu=True)
        self.similarity = nn.Linear(width, width, bias=False)
        self.convolutions = nn.ModuleList(nn.Linear(width, width, bias=False) for _ in range(layers))
        self.last_relation: torch.Tensor | None = None

    def forward(self, rows: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:  # noqa: D102
        robot, humans, node_mask = graph_nodes(rows, mask, *self.dims)
        x = torch.cat([self.robot_embed(robot)[:, None], self.human_embed(humans)], dim=1)
        adjacency = masked_adjacency(self.similarity(x) @ x.transpose(1, 2), node_mask)
        self.last_relation = adjacency.detach()
        h = x
        for conv in self.convolutions:
            h = torch.relu(adjacency @ conv(h)) + h
        return h


class RGLValue(AttentionNetwork):
    """RGL's graph model and value head.

    Nodes: robot 6 -> (64, 32), humans 7 -> (64, 32) (world frame: 9 and 5, as in RGL). Relation: embedded Gaussian
    A = softmax(X W X^T). Two graph convolutions with skips, H_{l+1} = ReLU(A H_l W_l) + H_l. The
    value is an MLP (100, 100, 1) on the robot node.

    Shape:
        rows (B, N, 13), mask (B, N) True = padding -> (B,); `last_attention` (B, N): the robot's row of A.
    """

    def __init__(self, embed_dims: Sequence[int] = (64, 32), layers: int = 2,
                 value_dims: Sequence[int] = (100, 100, 1), robot_dim: int = ROBOT_DIM,
                 human_dim: int = HUMAN_DIM) -> None:
        super().__init__()
        self.graph = RelationalGraph(embed_dims, layers, robot_dim, human_dim)
        self.value = mlp(embed_dims[-1], value_dims)

    @property
    @torch.no_grad()
    def last_attention(self) -> torch.Tensor | None:
        """(B, N) the robot's row of the relation matrix in the last call (computed when asked for)."""
        return self.graph.last_relation[:, 0, 1:] if self.graph.last_relation is not None else None

    def forward(self, rows: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:  # noqa: D102
        return self.value(self.graph(rows, mask)[:, 0]).squeeze(-1)


class GCNValue(AttentionNetwork):
    """G-GCNRL: graph convolution over an attention-weighted adjacency, value at the robot node.

    The adjacency is a learned pairwise attention, a_ij = softmax_j(MLP([x_i, x_j])), over
    embeddings of the robot (6 -> 64, 32) and humans (7 -> 64, 32); two layers
    H_{l+1} = ReLU(A H_l W_l); value MLP (100, 100, 1) on [robot node, robot features].

    Shape:
        rows (B, N, 13), mask (B, N) -> (B,); `last_attention` (B, N): the robot's row of A.
    """

    def __init__(self, embed_dims: Sequence[int] = (64, 32), attention_dims: Sequence[int] = (64, 1),
                 layers: int = 2, value_dims: Sequence[int] = (100, 100, 1)) -> None:
        super().__init__()
        width = embed_dims[-1]
        self.robot_embed = mlp(ROBOT_DIM, embed_dims, last_relu=True)
        self.human_embed = mlp(HUMAN_DIM, embed_dims, last_relu=True)
        self.attention = mlp(2 * width, attention_dims)
        self.convolutions = nn.ModuleList(nn.Linear(width, width) for _ in range(layers))
        self.value = mlp(width + ROBOT_DIM, value_dims)
        self.last_attention: torch.Tensor | None = None

    def forward(self, rows: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:  # noqa: D102
        robot, humans, node_mask = graph_nodes(rows, mask)
        x = torch.cat([self.robot_embed(robot)[:, None], self.human_embed(humans)], dim=1)
        m = x.shape[1]
        pairs = torch.cat([x[:, :, None].expand(-1, m, m, -1), x[:, None].expand(-1, m, m, -1)], dim=-1)
        adjacency = masked_adjacency(self.attention(pairs).squeeze(-1), node_mask)
        self.last_attention = adjacency[:, 0, 1:].detach()
        h = x
        for conv in self.convolutions:
            h = torch.relu(adjacency @ conv(h))
        return self.value(torch.cat([h[:, 0], robot], dim=-1)).squeeze(-1)


class HumanPredictor(nn.Module):
    """MP-RGL's learned state predictor: its own relational graph, then an MLP per human node.

    It predicts each human's next velocity and integrates it over the control period `time_step`
    (as the simulator moves humans), giving next (px, py, vx, vy) in the current robot-centric
    frame; radii are kept. Trained by MSE against the true next states.

    Shape:
        rows (B, N, 13), mask (B, N) -> (B, N, 4)
    """

    def __init__(self, embed_dims: Sequence[int] = (64, 32), layers: int = 2,
                 motion_dims: Sequence[int] = (64, 2)) -> None:
        super().__init__()
        self.graph = RelationalGraph(embed_dims, layers)
        self.motion = mlp(embed_dims[-1], motion_dims)

    def forward(self, rows: torch.Tensor, mask: torch.Tensor | None, time_step: float) -> torch.Tensor:  # noqa: D102
        velocity = self.motion(self.graph(rows, mask)[:, 1:])
        position = rows[..., ROBOT_DIM : ROBOT_DIM + 2] + velocity * time_step
        return torch.cat([position, velocity], dim=-1)


class ModelPredictive(HumanPredicting):
    """A value network and a learned human predictor (MP-RGL's), trained together.

    `forward` is the value (what the planner and the TD loss use); `predictor` gives the humans'
    next states the planner looks ahead with (a robot can run it: no simulator oracle).

    Args:
        value_net: the value network (default RGL's, which makes MP-RGL; AEMCARL's makes AEMCARL-MP).

    """

    def __init__(self, value_net: AttentionNetwork | None = None) -> None:
        super().__init__()
        self.value_net = value_net if value_net is not None else RGLValue()
        self.predictor = HumanPredictor()

    @property
    def last_attention(self) -> torch.Tensor | None:
        """The value network's attention over the humans in its last call."""
        return self.value_net.last_attention

    def insight(self, attention: bool = False) -> dict[str, torch.Tensor]:
        """The value network's (attention weights; AEMCARL's GRU steps per token)."""
        return self.value_net.insight(attention)

    def forward(self, rows: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:  # noqa: D102
        return self.value_net(rows, mask)

    def predict(self, rows: torch.Tensor, mask: torch.Tensor, time_step: float) -> torch.Tensor:
        """Humans' next (px, py, vx, vy) in the robot frame, (B, N, 4)."""
        return self.predictor(rows, mask, time_step)

    def prediction_loss(self, rows: torch.Tensor, mask: torch.Tensor, targets: torch.Tensor,
                        time_step: float) -> torch.Tensor:
        """MSE of the predicted next (px, py, vx, vy) against the true ones, over real humans."""
        error = (self.predict(rows, mask, time_step) - targets) ** 2
        keep = (~mask).to(error.dtype)[..., None]
        return (error * keep).sum() / keep.sum().clamp(min=1) / error.shape[-1]


class ModelPredictiveRGL(ModelPredictive):
    """MP-RGL: RGL's value network with the learned predictor (the shipped mp_rgl_* checkpoints)."""

    def __init__(self) -> None:
        super().__init__(RGLValue())
