"""Plants: one engine's physics of the robot and its foot (:mod:`tulip_qp.plants.base`).

``fixed_foot`` and ``foot_contact`` run on Pinocchio; ``mujoco_plant`` on MuJoCo
(optional extra ``mujoco``) with the MJCF of ``mjcf`` generated from the URDF.
"""
