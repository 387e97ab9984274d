"""Code generation: the derived model (:func:`derive.model.build_model`) to C via CasADi."""
