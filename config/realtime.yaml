# Real-time operation: the limits a loop paced by the wall clock needs, read over a scenario.
#   ros2 run afc_ros plant_node --ros-args --params-file config/scenarios/paper_b.yaml --params-file config/realtime.yaml
#   python -m afc_ros.run config/scenarios/paper_b.yaml --params-file config/realtime.yaml --out runs/rt
# Why these values (doc/decisions/0014-shipped-real-time-limits.md):
# unlimited, the paper's law at 1 kHz tolerates one control period of loop delay and diverges
# at two; with 200 N m per joint it tracks through 10 ms of delay (max |e| 0.056 rad).  The
# paper's scenario files keep their unlimited torque so that lockstep runs stay the paper's.
plant_node:
  ros__parameters:
    mode: realtime
    thread_priority: 50            # SCHED_FIFO for every thread, as ros2_control's controller_manager (its default);
                                   # refused by the OS: one warning on how to allow it, normal scheduling
    effort_limit: [200.0]          # what the actuators deliver [N m], whatever is commanded, every joint
                                   # (a URDF arm: its own <limit effort> where that is lower)
    command_timeout: 0.1           # no command for 0.1 s (wall): ...
    on_command_timeout: zero       # ... the actuators let go

controller_node:
  ros__parameters:
    mode: realtime
    thread_priority: 50
    effort_limit: [200.0]          # the law clamps and stops adapting while clamped (URDF: as the plant)
    state_timeout: 0.1             # no joint state for 0.1 s (wall): zero torque until they return
    state_publish_rate: 100.0      # ~/state (internals for analysis) at 100 Hz: headroom for the 1 kHz loop
    trip:
      max_error: 1.0               # |e| beyond 1 rad (the paper's transient peaks at 0.5): trip
      action: zero

reference_node:
  ros__parameters:
    # 5 s ahead: a reference node that hears the plant's /clock late (DDS discovery took
    # 2.2-3.3 s in 8 of 10 starts here) still covers the controller's states meanwhile
    horizon_points: 5000
    # the loop's input, below the loop and above the recorder: at normal scheduling, beside two
    # busy processes on one core and the loop's SCHED_FIFO threads on the other, it went 7 s
    # without running here and the controller, out of samples, commanded zero torque for 8 s
    thread_priority: 45

recorder_node:
  ros__parameters:
    # recording a real-time run: below the loop (it preempts the recorder), above everything else
    #   ros2 run afc_ros recorder_node --ros-args -p output:=my_bag -p use_sim_time:=true --params-file config/realtime.yaml
    thread_priority: 40
