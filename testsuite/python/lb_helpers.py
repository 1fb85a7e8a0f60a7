"""Small builders shared by the LB tests."""

import cellflow


def make_fluid(box_l, agrid=1.0, tau=1.0, density=1.0, kinematic_viscosity=1.0 / 6.0,
               ext_force_density=(0., 0., 0.), time_step=None, **kwargs):
    system = cellflow.System(box_l=box_l, time_step=time_step or tau)
    lbf = cellflow.lb.LBFluid(agrid=agrid, tau=tau, density=density,
                              kinematic_viscosity=kinematic_viscosity,
                              ext_force_density=ext_force_density, **kwargs)
    system.lb = lbf
    return system, lbf
