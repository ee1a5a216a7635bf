"""Cutting-edge hone radius and its variability (Schimmel, Manjunathaiah & Endres, 2000).

Profiles and the hone-radius fit live in :mod:`honed.edge.profile`, :mod:`honed.edge.radius`
and :mod:`honed.edge.synthetic`; the statistics of radius tables (nested ANOVA, variance
components, along-edge and corner studies) in :mod:`honed.edge.variability`; force analysis in
:mod:`honed.edge.forces`; the simulated reproduction of the paper's study in
:mod:`honed.edge.study`.

References
----------
Schimmel, R. J., Manjunathaiah, J., Endres, W. J., 2000, "Edge Radius Variability and Force
Measurement Considerations", J. Manuf. Sci. Eng. 122, pp. 590-593. doi:10.1115/1.1285920
"""

from __future__ import annotations

__all__: list[str] = []
