"""Element kernels, each written for ONE element and batched with ``jax.vmap``.

Every kernel returns element matrices in the element's local DOF order, which is the global
per-node order ``[u, v, theta_x, theta_y, theta_z]`` of the nodes it connects.
"""
