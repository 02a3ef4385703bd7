"""The built-in MuJoCo tasks: HalfCheetah-v5 forward or backward (cheetah-dir), Ant-v5 along +x, -x,
+y or -y (ant-dir), and Ant-v5 with episodes never cut short by a fall (ant-dir-full)."""

from __future__ import annotations

from dataclasses import replace

from .body import Body, Direction, Within
from .task import MujocoTask

X, Y = 0, 1

CHEETAH_DIR = MujocoTask(
    "cheetah-dir",
    "HalfCheetah-v5 forward or backward (MuJoCo)",
    Body(
        "HalfCheetah-v5",
        (),
        observations=17,
        actuators=6,
        observed_qpos_from=1,
        ctrl_cost_weight=0.1,
        # scripts/calibrate_tasks.py
        observation_mean=(
            -0.13247706498216494,
            0.04085781713686018,
            0.03183858143862887,
            0.03463024891075883,
            0.004722187078789758,
            -0.06359567545964558,
            -0.03393807612240476,
            -0.08652497181206331,
            0.011082403064819196,
            -0.007332836827067111,
            -0.0009477567632309067,
            -0.00035943159658151076,
            -0.00551394116753803,
            -0.00866728559514791,
            -0.0020268706309715893,
            0.014940942494354245,
            0.007917744660866925,
        ),
        observation_sd=(
            0.04694647866085059,
            0.0792200108229627,
            0.1955963712102697,
            0.21283672988202113,
            0.18626027645072296,
            0.2547219110706515,
            0.23261557690631807,
            0.16693119921540253,
            0.16453297426291355,
            0.27253578154971164,
            0.2672462414986885,
            0.6897006428371728,
            0.7088807756019352,
            0.5918417367083765,
            0.7863695573449,
            0.9538826116006756,
            0.4590273218460898,
        ),
    ),
    (Direction("forward", X, 1.0), Direction("backward", X, -1.0)),
)

ANT_DIR = MujocoTask(
    "ant-dir",
    "Ant-v5 along +x, -x, +y or -y (MuJoCo)",
    Body(
        "Ant-v5",
        (("include_cfrc_ext_in_observation", False),),
        observations=27,
        actuators=8,
        observed_qpos_from=2,
        ctrl_cost_weight=0.5,
        velocity_body=1,  # the torso: Gymnasium's x_velocity and y_velocity
        healthy_ranges=(Within(2, 1, 0.2, 1.0),),  # z
        healthy_finite=True,
        healthy_reward=1.0,
        contact_cost_weight=5e-4,
        contact_force_range=(-1.0, 1.0),
        terminate_when_unhealthy=True,
        # scripts/calibrate_tasks.py
        observation_mean=(
            0.5194732067391595,
            0.8780703022453626,
            -0.00658578576355775,
            -0.005400471939940068,
            0.041214164723260505,
            -0.008472879751030131,
            0.8420430717007757,
            -0.028210269007821132,
            -0.7286692162558807,
            0.0088435669829572,
            -0.7752965235215514,
            -0.0030900262102401535,
            0.7460193256694447,
            0.013071411679349876,
            0.003929566151316696,
            -0.008123538653293691,
            -0.000801591017331418,
            -2.5273401659009343e-05,
            0.007110303375893539,
            -0.0011527780407637024,
            0.013994371753167463,
            -0.0005948516877740796,
            -0.011176312859326054,
            0.0008364520253355273,
            -0.011637090977516761,
            -0.0009069144095354046,
            0.011641382815960374,
        ),
        observation_sd=(
            0.05728368122387615,
            0.29767366544099555,
            0.06182116176721873,
            0.055431783284027314,
            0.36292871136389543,
            0.38433609967526505,
            0.27677684910789474,
            0.38095700290623524,
            0.2656426206699462,
            0.3876239846992328,
            0.2788262851521025,
            0.3985124168745617,
            0.2475806183782346,
            0.22437503896153396,
            0.18717644276762502,
            0.17686925660774017,
            0.27753620157552805,
            0.1920071631766154,
            0.27043337580594146,
            0.6608593642945739,
            0.6013774778749683,
            0.7494698991335187,
            0.5345006706934188,
            0.7456419703201863,
            0.4669217444206217,
            0.6674794553286303,
            0.5431025910755372,
        ),
    ),
    (Direction("+x", X, 1.0), Direction("-x", X, -1.0), Direction("+y", Y, 1.0), Direction("-y", Y, -1.0)),
)

# ant-dir with every episode its full length: a fall costs the healthy reward of the steps after it
# instead of ending the episode. Under ant-dir's termination, with the paper's network, the control
# cost of near-saturated motors exceeds the healthy reward, so falling at once beats staying up
# (docs/results/tasks.md); without termination every genome is scored over 1000 steps.
ANT_DIR_FULL = MujocoTask(
    "ant-dir-full",
    "Ant-v5 along +x, -x, +y or -y, episodes never cut short by a fall (MuJoCo)",
    replace(
        ANT_DIR.body,
        make_kwargs=ANT_DIR.body.make_kwargs + (("terminate_when_unhealthy", False),),
        terminate_when_unhealthy=False,
    ),
    ANT_DIR.directions,
)
