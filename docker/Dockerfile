# AutoSim in a container, on the official ROS 2 Jazzy image.
# Untested here: the development machines have no Docker engine. The set-up
# is the project's own (scripts/autosim_env.py) in its "system ROS" mode: it
# sees the sourced /opt/ros/jazzy, so the ros-jazzy-* wheels are not
# installed; the Python requirements are the same pinned files as anywhere.
#
#   docker build -f docker/Dockerfile -t autosim .
#   docker run --rm -v "$PWD/runs:/autosim/runs" autosim                    # default campaign
#   docker run --rm autosim python3 scripts/run_tests.py -m "not slow"     # tests
FROM ros:jazzy-ros-base

RUN apt-get update \
    && apt-get install -y --no-install-recommends python3-venv python3-pip \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /autosim
COPY requirements/ requirements/
COPY scripts/ scripts/
COPY ros2_ws/src/ ros2_ws/src/
COPY campaigns/ campaigns/
COPY scenarios/ scenarios/
COPY examples/ examples/
COPY tests/ tests/
COPY docs/ docs/
COPY conftest.py pytest.ini README.md ./

SHELL ["/bin/bash", "-c"]
# Venv (with system site packages), pinned requirements, colcon build.
RUN source /opt/ros/jazzy/setup.bash && python3 scripts/autosim_env.py

COPY docker/entrypoint.sh /entrypoint.sh
ENTRYPOINT ["/entrypoint.sh"]
CMD ["python3", "scripts/run_campaign.py"]
