# Areas in dependency order; each defines gait_<area>_lib and gait_<area>_dep.
subdir('base')   # error codes, small dense linear algebra
subdir('cv')     # OpenCV shim (C++ behind extern "C"): PCA/LDA, plots, images
subdir('model')  # planar 5/7/9-link body model: dynamics, linearisation
subdir('io')     # trial in memory; C3D, TRC/MOT, Kinect CSV readers; C3D writer
subdir('kin')    # kinematics: sagittal plane, joint centres, filters, events, strides
subdir('sim')    # ballistic reference, MPC, gait simulation
subdir('dyn')    # inverse dynamics with GRF, energy criteria, centre of mass
subdir('fit')    # subject-specific model fitting by MPC-driven simulation
subdir('id')     # fitting, signatures, matching, deviation scores
