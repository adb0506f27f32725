"""Laboratory analysis of rockfill tests (thesis Ch. II §4, Ch. III, Ch. IV §2, Ch. V §4).

Pure numpy/scipy/pandas; never imports the DEM engine. Inputs are SI (readers convert declared
units once); results are frozen dataclasses or DataFrames with ``plot(ax=None)`` where a figure
belongs.

=================  ===================================================================
module             what it holds
=================  ===================================================================
``io``             validated CSV/Excel reader with units in header brackets
``crushing``       A1: crushing records, failure peak, σ_f = F_f/d² (Eq. IV.4)
``weibull``        A2: mean-rank LSQ (Eqs. IV.2-3), ASTM C1239 MLE, Anderson-Darling
``size_effect``    A3: size hardening σ0 = k σ_ref (d/d_ref)^b (Eq. IV.5), −3/m, −2/m
``gradation``      A4: Gradation, D_x, C_u, C_c
``fractal``        A4: fractal dimension by mass and by count (Eqs. III.6, V.18, V.19)
``breakage_indices`` A5: the seven breakage indices (Eqs. III.7, III.8, III.9)
``scaling``        A6: scalping, parallel, quadratic, replacement, hybrid
``density``        A7: relative density (Eq. II.2), λ (Eq. III.1), ρ_d(λ) (Eq. III.2)
``triaxial``       A8: ASTM D7181 failure, φ_f, E_1, K_1, M_f, M_d, Eqs. III.4-5
``compression``    A9: yield at maximum curvature, post-yield slope, 1/(2b) (Eq. V.17)
=================  ===================================================================
"""

from types import ModuleType as _ModuleType

from rockfill.lab.breakage_indices import (
    breakage_factor_nakata, breakage_index_lade, breakage_index_marsal, breakage_potential_hardin,
    fit_breakage_trend, relative_breakage_einav, relative_breakage_hardin, relative_breakage_xiao,
    relative_crushing_lee_farhoomand,
)
from rockfill.lab.compression import (
    analyse_compression, compressibility_modulus, compression_records_table, find_yield_point,
    fit_post_yield_slope, post_yield_slope_prediction, read_compression_records, yield_stress,
)
from rockfill.lab.crushing import (
    crushing_records_table, crushing_strength, find_failure, peak_force, read_crushing_records, stress_strain,
)
from rockfill.lab.density import (
    dry_density, fit_density_lambda, grading_parameter, predict_dry_density, relative_density_from_dry_density,
    relative_density_from_void_ratio, target_dry_density, void_ratio,
)
from rockfill.lab.fractal import (
    FractalFit, developed_size_range, fractal_dimension_count, fractal_dimension_mass, fractal_gradation,
)
from rockfill.lab.gradation import Gradation, curvature_coefficient, d_x, read_gradations, uniformity_coefficient
from rockfill.lab.scaling import (
    scale_gradation, scale_hybrid, scale_parallel, scale_quadratic, scale_replacement, scale_scalping,
)
from rockfill.lab.size_effect import classify_size_effect, fit_size_hardening, size_effect_exponents
from rockfill.lab.triaxial import (
    fit_index_size_trend, fit_size_trend, fit_two_level_trend, friction_angle, read_triaxial_records,
    tabulate_triaxial_indexes, triaxial_indexes, triaxial_records_table,
)
from rockfill.lab.weibull import (
    anderson_darling, fit_weibull_lsq, fit_weibull_mle, mean_strength, mean_weibull_modulus,
    survival_probability_mean_rank,
)

# the functions and classes above, not the submodules their imports bind here
__all__ = [n for n, v in dict(globals()).items() if not n.startswith("_") and not isinstance(v, _ModuleType)]
