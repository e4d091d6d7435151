# geonav on Kubernetes: one trainer pod (the four learners, then the distiller and the
# report, on one volume), and per region a StatefulSet of actor pods, each pod one host of the
# topology (`geonav up --host <pod name>`). zenoh in peer mode: the learners listen on
# trainer:7450-7453 (UDP) and only the actors dial, over mutual TLS in QUIC with passwords, and the learners
# enforce the run's access rules (docs/security.md). Config and topology as a ConfigMap;
# certificates and passwords as one Secret per StatefulSet, so an actor pod holds only its own
# region's actor credentials (made by `geonav credentials` and `kubectl create secret`, see
# docs/deploy.md).
# Checked against the Kubernetes schemas by the tests (kubernetes-validate); not tested on a
# real cluster.
apiVersion: v1
kind: Namespace
metadata:
  name: geonav
---
apiVersion: v1
kind: ConfigMap
metadata:
  name: geonav-config
  namespace: geonav
data:
  config.toml: |
    # The run's config over the `quick` preset (docs/config.md); the same on every pod.
    [transport.zenoh]
    base_port = 7450
  topology.toml: |
    transport = "zenoh"
    distiller = "trainer"
    [security]
    tls = true
    mtls = true
    root_ca = "/etc/geonav/tls/ca.crt"
    certificates = "/etc/geonav/tls"
    users_file = "/etc/geonav/tls/users.txt"
    access_control = true
    [hosts.trainer]
    address = "trainer.geonav.svc.cluster.local"
    [hosts.actors-a-0]
    address = "actors-a-0.actors-a.geonav.svc.cluster.local"
    [hosts.actors-a-1]
    address = "actors-a-1.actors-a.geonav.svc.cluster.local"
    [hosts.actors-b-0]
    address = "actors-b-0.actors-b.geonav.svc.cluster.local"
    [hosts.actors-b-1]
    address = "actors-b-1.actors-b.geonav.svc.cluster.local"
    [hosts.actors-c-0]
    address = "actors-c-0.actors-c.geonav.svc.cluster.local"
    [hosts.actors-c-1]
    address = "actors-c-1.actors-c.geonav.svc.cluster.local"
    [hosts.actors-d-0]
    address = "actors-d-0.actors-d.geonav.svc.cluster.local"
    [hosts.actors-d-1]
    address = "actors-d-1.actors-d.geonav.svc.cluster.local"
    [[process]]
    role = "learner"
    region = "A"
    host = "trainer"
    [[process]]
    role = "actor"
    region = "A"
    host = "actors-a-0"
    [[process]]
    role = "actor"
    region = "A"
    host = "actors-a-1"
    [[process]]
    role = "learner"
    region = "B"
    host = "trainer"
    [[process]]
    role = "actor"
    region = "B"
    host = "actors-b-0"
    [[process]]
    role = "actor"
    region = "B"
    host = "actors-b-1"
    [[process]]
    role = "learner"
    region = "C"
    host = "trainer"
    [[process]]
    role = "actor"
    region = "C"
    host = "actors-c-0"
    [[process]]
    role = "actor"
    region = "C"
    host = "actors-c-1"
    [[process]]
    role = "learner"
    region = "D"
    host = "trainer"
    [[process]]
    role = "actor"
    region = "D"
    host = "actors-d-0"
    [[process]]
    role = "actor"
    region = "D"
    host = "actors-d-1"
---
apiVersion: v1
kind: Service
metadata:
  name: trainer
  namespace: geonav
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: geonav
    geonav/host: trainer
  ports:
    - {name: learner-a, port: 7450, protocol: UDP}
    - {name: learner-b, port: 7451, protocol: UDP}
    - {name: learner-c, port: 7452, protocol: UDP}
    - {name: learner-d, port: 7453, protocol: UDP}
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: trainer
  namespace: geonav
spec:
  serviceName: trainer
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: geonav
      geonav/host: trainer
  template:
    metadata:
      labels:
        app.kubernetes.io/name: geonav
        geonav/host: trainer
    spec:
      securityContext: {fsGroup: 10001}
      terminationGracePeriodSeconds: 40
      containers:
        - name: geonav
          image: geonav:0.1.0
          args: ["--config", "/etc/geonav/config.toml", "up", "--topology", "/etc/geonav/topology.toml", "--host", "trainer", "--results", "/var/lib/geonav/results", "--json"]
          ports:
            - {containerPort: 7450, protocol: UDP}
            - {containerPort: 7451, protocol: UDP}
            - {containerPort: 7452, protocol: UDP}
            - {containerPort: 7453, protocol: UDP}
          resources:
            requests: {cpu: "4", memory: 8Gi}
          env:
            - name: POD_NAME
              valueFrom:
                fieldRef:
                  fieldPath: metadata.name
            - name: RUST_LOG
              value: "info,zenoh=error,zenoh_transport=error"
          volumeMounts:
            - {name: config, mountPath: /etc/geonav, readOnly: true}
            - {name: tls, mountPath: /etc/geonav/tls, readOnly: true}
            - {name: results, mountPath: /var/lib/geonav}
            - {name: shm, mountPath: /dev/shm}
          securityContext:
            runAsNonRoot: true
            runAsUser: 10001
            allowPrivilegeEscalation: false
      volumes:
        - name: config
          configMap: {name: geonav-config}
        - name: tls
          secret: {secretName: geonav-tls-trainer, defaultMode: 0440}
        - name: shm
          emptyDir: {medium: Memory}
  volumeClaimTemplates:
    - metadata:
        name: results
      spec:
        accessModes: [ReadWriteOnce]
        resources:
          requests:
            storage: 20Gi
---
apiVersion: v1
kind: Service
metadata:
  name: actors-a
  namespace: geonav
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: geonav
    geonav/region: "a"
  ports:
    - {name: unused, port: 1}
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: actors-a
  namespace: geonav
spec:
  serviceName: actors-a
  replicas: 2
  podManagementPolicy: Parallel
  selector:
    matchLabels:
      app.kubernetes.io/name: geonav
      geonav/region: "a"
  template:
    metadata:
      labels:
        app.kubernetes.io/name: geonav
        geonav/region: "a"
    spec:
      securityContext: {fsGroup: 10001}
      terminationGracePeriodSeconds: 30
      containers:
        - name: geonav
          image: geonav:0.1.0
          # The pod's name (actors-a-0, actors-a-1) is its host in the topology.
          args: ["--config", "/etc/geonav/config.toml", "up", "--topology", "/etc/geonav/topology.toml", "--host", "$(POD_NAME)", "--results", "/var/lib/geonav/results", "--json"]
          resources:
            requests: {cpu: "1", memory: 1Gi}
          env:
            - name: POD_NAME
              valueFrom:
                fieldRef:
                  fieldPath: metadata.name
            - name: RUST_LOG
              value: "info,zenoh=error,zenoh_transport=error"
          volumeMounts:
            - {name: config, mountPath: /etc/geonav, readOnly: true}
            - {name: tls, mountPath: /etc/geonav/tls, readOnly: true}
            - {name: results, mountPath: /var/lib/geonav}
            - {name: shm, mountPath: /dev/shm}
          securityContext:
            runAsNonRoot: true
            runAsUser: 10001
            allowPrivilegeEscalation: false
      volumes:
        - name: config
          configMap: {name: geonav-config}
        - name: tls
          secret: {secretName: geonav-tls-actors-a, defaultMode: 0440}
        - name: shm
          emptyDir: {medium: Memory}
        - name: results
          emptyDir: {}
---
apiVersion: v1
kind: Service
metadata:
  name: actors-b
  namespace: geonav
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: geonav
    geonav/region: "b"
  ports:
    - {name: unused, port: 1}
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: actors-b
  namespace: geonav
spec:
  serviceName: actors-b
  replicas: 2
  podManagementPolicy: Parallel
  selector:
    matchLabels:
      app.kubernetes.io/name: geonav
      geonav/region: "b"
  template:
    metadata:
      labels:
        app.kubernetes.io/name: geonav
        geonav/region: "b"
    spec:
      securityContext: {fsGroup: 10001}
      terminationGracePeriodSeconds: 30
      containers:
        - name: geonav
          image: geonav:0.1.0
          # The pod's name (actors-b-0, actors-b-1) is its host in the topology.
          args: ["--config", "/etc/geonav/config.toml", "up", "--topology", "/etc/geonav/topology.toml", "--host", "$(POD_NAME)", "--results", "/var/lib/geonav/results", "--json"]
          resources:
            requests: {cpu: "1", memory: 1Gi}
          env:
            - name: POD_NAME
              valueFrom:
                fieldRef:
                  fieldPath: metadata.name
            - name: RUST_LOG
              value: "info,zenoh=error,zenoh_transport=error"
          volumeMounts:
            - {name: config, mountPath: /etc/geonav, readOnly: true}
            - {name: tls, mountPath: /etc/geonav/tls, readOnly: true}
            - {name: results, mountPath: /var/lib/geonav}
            - {name: shm, mountPath: /dev/shm}
          securityContext:
            runAsNonRoot: true
            runAsUser: 10001
            allowPrivilegeEscalation: false
      volumes:
        - name: config
          configMap: {name: geonav-config}
        - name: tls
          secret: {secretName: geonav-tls-actors-b, defaultMode: 0440}
        - name: shm
          emptyDir: {medium: Memory}
        - name: results
          emptyDir: {}
---
apiVersion: v1
kind: Service
metadata:
  name: actors-c
  namespace: geonav
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: geonav
    geonav/region: "c"
  ports:
    - {name: unused, port: 1}
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: actors-c
  namespace: geonav
spec:
  serviceName: actors-c
  replicas: 2
  podManagementPolicy: Parallel
  selector:
    matchLabels:
      app.kubernetes.io/name: geonav
      geonav/region: "c"
  template:
    metadata:
      labels:
        app.kubernetes.io/name: geonav
        geonav/region: "c"
    spec:
      securityContext: {fsGroup: 10001}
      terminationGracePeriodSeconds: 30
      containers:
        - name: geonav
          image: geonav:0.1.0
          # The pod's name (actors-c-0, actors-c-1) is its host in the topology.
          args: ["--config", "/etc/geonav/config.toml", "up", "--topology", "/etc/geonav/topology.toml", "--host", "$(POD_NAME)", "--results", "/var/lib/geonav/results", "--json"]
          resources:
            requests: {cpu: "1", memory: 1Gi}
          env:
            - name: POD_NAME
              valueFrom:
                fieldRef:
                  fieldPath: metadata.name
            - name: RUST_LOG
              value: "info,zenoh=error,zenoh_transport=error"
          volumeMounts:
            - {name: config, mountPath: /etc/geonav, readOnly: true}
            - {name: tls, mountPath: /etc/geonav/tls, readOnly: true}
            - {name: results, mountPath: /var/lib/geonav}
            - {name: shm, mountPath: /dev/shm}
          securityContext:
            runAsNonRoot: true
            runAsUser: 10001
            allowPrivilegeEscalation: false
      volumes:
        - name: config
          configMap: {name: geonav-config}
        - name: tls
          secret: {secretName: geonav-tls-actors-c, defaultMode: 0440}
        - name: shm
          emptyDir: {medium: Memory}
        - name: results
          emptyDir: {}
---
apiVersion: v1
kind: Service
metadata:
  name: actors-d
  namespace: geonav
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: geonav
    geonav/region: "d"
  ports:
    - {name: unused, port: 1}
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: actors-d
  namespace: geonav
spec:
  serviceName: actors-d
  replicas: 2
  podManagementPolicy: Parallel
  selector:
    matchLabels:
      app.kubernetes.io/name: geonav
      geonav/region: "d"
  template:
    metadata:
      labels:
        app.kubernetes.io/name: geonav
        geonav/region: "d"
    spec:
      securityContext: {fsGroup: 10001}
      terminationGracePeriodSeconds: 30
      containers:
        - name: geonav
          image: geonav:0.1.0
          # The pod's name (actors-d-0, actors-d-1) is its host in the topology.
          args: ["--config", "/etc/geonav/config.toml", "up", "--topology", "/etc/geonav/topology.toml", "--host", "$(POD_NAME)", "--results", "/var/lib/geonav/results", "--json"]
          resources:
            requests: {cpu: "1", memory: 1Gi}
          env:
            - name: POD_NAME
              valueFrom:
                fieldRef:
                  fieldPath: metadata.name
            - name: RUST_LOG
              value: "info,zenoh=error,zenoh_transport=error"
          volumeMounts:
            - {name: config, mountPath: /etc/geonav, readOnly: true}
            - {name: tls, mountPath: /etc/geonav/tls, readOnly: true}
            - {name: results, mountPath: /var/lib/geonav}
            - {name: shm, mountPath: /dev/shm}
          securityContext:
            runAsNonRoot: true
            runAsUser: 10001
            allowPrivilegeEscalation: false
      volumes:
        - name: config
          configMap: {name: geonav-config}
        - name: tls
          secret: {secretName: geonav-tls-actors-d, defaultMode: 0440}
        - name: shm
          emptyDir: {medium: Memory}
        - name: results
          emptyDir: {}
