"""Design and verification on top of the analyses, differentiable end to end.

* ``objectives``: peak and probe radii as differentiable objectives, with their gradients;
* ``sensitivity``: parameter sensitivities of the peaks, and their report;
* ``fit``: fitting model parameters to measured responses (Levenberg-Marquardt, identifiability);
* ``tolerance``: influence coefficients, worst-case unbalance, permissible unbalance;
* ``standards``: the API 617 / ISO 21940 limits used by the reports.
"""

from __future__ import annotations
