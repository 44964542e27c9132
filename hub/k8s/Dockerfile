# The colorlab class's single-user image for Zero to JupyterHub (KubeSpawner).
# Built from a student bundle, so it holds no masters and no grader, and from the kit's pins:
#   .venv/bin/colorlab bundle build/colorlab-student --assignments none
#   docker build -f hub/k8s/Dockerfile -t colorlab-singleuser:0.1.0 build/colorlab-student
# (the same pins and the same package set as ./kit's .venv-hub, which ./kit test builds and checks)
FROM python:3.11-slim-bookworm
RUN apt-get update \
 && apt-get install -y --no-install-recommends git \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --create-home --uid 1000 --gid 100 jovyan
COPY . /opt/colorlab
RUN pip install --no-cache-dir -c /opt/colorlab/constraints.txt \
        "/opt/colorlab[lab]" jupyterhub nbgrader nbgitpuller \
 && jupyter server extension disable --sys-prefix nbgrader.server_extensions.formgrader \
 && jupyter server extension disable --sys-prefix nbgrader.server_extensions.course_list \
 && jupyter labextension disable --level=sys_prefix @jupyter/nbgrader:create-assignment \
 && jupyter labextension disable --level=sys_prefix @jupyter/nbgrader:course-list
USER 1000
WORKDIR /home/jovyan
ENV MPLBACKEND=Agg
CMD ["jupyterhub-singleuser"]
