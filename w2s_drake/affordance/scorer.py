"""AffordanceScorer: the affordance model as a Drake system (the pipeline diagram)."""

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from w2s_drake.affordance.affordance_model import AffordanceModel, probability
from w2s_drake.skills.scene_observation import SceneObservation


class AffordanceScorer(LeafSystem):
    """Scores the arm's configuration for the observed scene.

    .. pydrake_system::

        name: AffordanceScorer
        input_ports:
        - scene_observation
        - panda_q
        output_ports:
        - score
        - logit

    ``scene_observation`` is a SceneObservation (world frame); ``panda_q`` the 7 arm
    joint angles (rad); ``score`` the predicted success probability, ``logit`` its
    logit. The scene's SA features are a cache entry that depends on the observation
    input only, so a new q is scored without encoding the scene again.
    """

    def __init__(self, model: AffordanceModel):
        super().__init__()
        self._model = model
        empty = SceneObservation(
            target_W=np.zeros((0, 3), np.float32),
            obstacles_W=np.zeros((0, 3), np.float32),
            q_views=np.zeros((0, 7)),
            target_raw_count=0,
            obstacle_raw_count=0,
        )
        self._observation_port = self.DeclareAbstractInputPort(
            "scene_observation", Value(empty)
        )
        self._q_port = self.DeclareVectorInputPort("panda_q", 7)
        self._encoding = self.DeclareCacheEntry(
            description="scene encoding",
            value_producer=ValueProducer(
                allocate=lambda: Value(object()), calc=self._calc_encoding
            ),
            prerequisites_of_calc={self._observation_port.ticket()},
        )
        self.DeclareVectorOutputPort(
            "logit", BasicVector(1), self._calc_logit, {self.all_input_ports_ticket()}
        )
        self.DeclareVectorOutputPort(
            "score", BasicVector(1), self._calc_score, {self.all_input_ports_ticket()}
        )

    def _calc_encoding(self, context, value) -> None:
        observation = self._observation_port.Eval(context)
        if len(observation.target_W) == 0:
            raise ValueError("AffordanceScorer: the scene observation has no target")
        value.set_value(
            self._model.encode(observation.target_W, observation.obstacles_W)
        )

    def _logit(self, context) -> float:
        encoding = self._encoding.Eval(context)  # encoded once per observation
        q = self._q_port.Eval(context)
        return float(self._model.logits(encoding, q[None])[0])

    def _calc_logit(self, context, output) -> None:
        output.SetAtIndex(0, self._logit(context))

    def _calc_score(self, context, output) -> None:
        output.SetAtIndex(0, float(probability(self._logit(context))))
