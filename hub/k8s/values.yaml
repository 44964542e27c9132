# Zero to JupyterHub values for a colorlab class (helm chart "jupyterhub"; checked against the
# chart's schema at z2jh commit 48ea50e3, see NOTICE). Not run here: no cluster. Fill in the
# places marked SET.
#   helm upgrade --install colorlab jupyterhub/jupyterhub -f hub/k8s/values.yaml
hub:
  config:
    JupyterHub:
      authenticator_class: native          # instructor approves each sign-up at /hub/authorize
    Authenticator:
      admin_users: [instructor]            # SET: the instructor's hub name
      allowed_users: []                    # SET: the roster's names
    NativeAuthenticator:
      open_signup: false
      minimum_password_length: 10
      check_common_password: true
      allowed_failed_logins: 5
      seconds_before_next_try: 60
  extraConfig:
    colorlab: |
      # nbgrader's exchange checks Unix permissions, so every student needs a uid of their own
      # (the image's jovyan uid 1000 for all would let students read each other's submissions)
      c.KubeSpawner.uid = lambda spawner: 20000 + spawner.user.id
      c.KubeSpawner.gid = 100
      c.KubeSpawner.fs_gid = 100
      # the instructor's pod gets the formgrader and the course volume; students do not
      def _role(spawner):
          if spawner.user.admin:
              spawner.volumes = spawner.volumes + [{"name": "course", "persistentVolumeClaim": {"claimName": "colorlab-course"}}]
              spawner.volume_mounts = spawner.volume_mounts + [{"name": "course", "mountPath": "/srv/colorlab/course"}]
              spawner.environment["JUPYTER_CONFIG_PATH"] = "/etc/colorlab/instructor"
          else:
              spawner.environment["JUPYTER_CONFIG_PATH"] = "/etc/colorlab/student"
      c.KubeSpawner.pre_spawn_hook = _role

proxy:
  https:
    enabled: true
    hosts: [colorlab.invalid]              # SET: the class's host name
    letsencrypt:
      contactEmail: ""                     # SET: who Let's Encrypt writes to

singleuser:
  image:
    name: colorlab-singleuser              # SET: your registry's path to hub/k8s/Dockerfile's image
    tag: "0.1.0"
  defaultUrl: /lab
  memory:
    limit: 1G
    guarantee: 512M
  cpu:
    limit: 1
    guarantee: 0.25
  storage:
    type: dynamic
    capacity: 2Gi
    extraVolumes:
      - name: exchange                     # ReadWriteMany (NFS or similar), root 1777, shared by all
        persistentVolumeClaim:
          claimName: colorlab-nbgrader-exchange
    extraVolumeMounts:
      - name: exchange
        mountPath: /srv/nbgrader/exchange
  extraFiles:
    student-nbgrader:
      mountPath: /etc/colorlab/student/nbgrader_config.py
      stringData: |
        c = get_config()
        c.CourseDirectory.course_id = "colorlab"
        c.Exchange.root = "/srv/nbgrader/exchange"
    instructor-nbgrader:
      mountPath: /etc/colorlab/instructor/nbgrader_config.py
      stringData: |
        c = get_config()
        c.CourseDirectory.course_id = "colorlab"
        c.Exchange.root = "/srv/nbgrader/exchange"
        c.CourseDirectory.root = "/srv/colorlab/course"
  lifecycleHooks:
    postStart:
      exec:
        # lessons by nbgitpuller's rules (the student's edits win); SET the lessons' git URL
        command: ["gitpuller", "http://colorlab-lessons/lessons-en.git", "main", "lessons"]

cull:
  enabled: true
  timeout: 3600
  every: 60
