openapi: 3.1.0
info:
  title: tagsight
  description: 'Finds RFID-tagged objects indoors: RSSI fingerprinting fused with RGB-D detection.'
  license:
    name: MIT
    identifier: MIT
  version: 0.1.0
paths:
  /api/v1/cameras/{camera}:
    get:
      tags:
      - cameras
      operationId: cameras_get
      parameters:
      - name: camera
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The camera
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Camera'
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such camera
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
    delete:
      tags:
      - cameras
      operationId: cameras_delete
      parameters:
      - name: camera
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '204':
          description: Deleted with its frames
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such camera
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/cameras/{camera}/frames:
    post:
      tags:
      - frames
      operationId: frames_upload
      parameters:
      - name: camera
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: wait
        in: query
        description: Answer with the result (200) instead of 202 at once.
        required: false
        schema:
          type:
          - boolean
          - 'null'
      - name: mode
        in: query
        description: '`fused` (default), `rgb` (whole image, no RFID) or `rfid` (no vision).'
        required: false
        schema:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/FrameMode'
      requestBody:
        description: 'multipart/form-data: `rgb` (PNG or JPEG, the camera''s size), `depth` (optional 16-bit PNG), `timestamp` (optional RFC 3339)'
        content:
          multipart/form-data:
            schema:
              type: string
        required: true
      responses:
        '200':
          description: 'With wait=true: the result'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/FrameResult'
        '202':
          description: Queued
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/FrameAccepted'
        '400':
          description: Malformed multipart body
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such camera
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not multipart, or an image neither PNG nor JPEG
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Wrong image size, 8-bit depth, truncated image, bad mode
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: The worker queue is full; retry after the Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/cameras/{camera}/frames/latest:
    get:
      tags:
      - frames
      operationId: frames_latest
      parameters:
      - name: camera
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The result of the camera's newest processed frame, as its frame event carried it
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/FrameResult'
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such camera, or no frame processed yet
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/cameras/{camera}/frames/{frame}:
    get:
      tags:
      - frames
      operationId: frames_get
      parameters:
      - name: camera
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: frame
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The frame's result (status queued until processed)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/FrameResult'
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such camera or frame
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/cameras/{camera}/frames/{frame}/rgb:
    get:
      tags:
      - frames
      operationId: frames_rgb
      parameters:
      - name: camera
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: frame
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The uploaded image of one of the camera's latest frames
          content:
            image/png: {}
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such frame, or no longer kept
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/cameras/{camera}/frames/{frame}/samples:
    post:
      tags:
      - teaching
      operationId: teaching_sample_from_frame
      parameters:
      - name: camera
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: frame
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/FrameSampleRequest'
        required: true
      responses:
        '201':
          description: The box's crop is stored as the object's sample; its sample counts
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SampleCounts'
        '400':
          description: A path parameter does not parse; Malformed JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such camera, frame or object
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not application/json
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: A box outside the frame or too small, an object of another site, or a frame whose images are no longer kept
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/devices/{device}:
    get:
      tags:
      - devices
      operationId: devices_get
      parameters:
      - name: device
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The device with its status
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/DeviceView'
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such device
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
    delete:
      tags:
      - devices
      operationId: devices_delete
      parameters:
      - name: device
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '204':
          description: Deleted; its connection is closed
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such device
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/devices/{device}/impinj:
    post:
      tags:
      - readings
      operationId: impinj_post_to_device
      parameters:
      - name: device
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        description: 'The same events as the site''s Impinj route, from this device whatever hostname they carry: the reader''s webhook URL needs no hostname match'
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ImpinjEvents'
          application/x-ndjson:
            schema:
              type: string
        required: true
      responses:
        '202':
          description: Events accepted
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ImpinjAccepted'
        '400':
          description: Not JSON / NDJSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such device
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: The device is disabled
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not application/json
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Not an impinj-iot device, an invalid EPC, an RSSI out of range or a timestamp more than 5 s ahead; nothing was accepted
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/objects:
    get:
      tags:
      - objects
      operationId: objects_find
      parameters:
      - name: name
        in: query
        description: Only objects with this name; case does not count.
        required: false
        schema:
          type:
          - string
          - 'null'
      responses:
        '200':
          description: Objects of every site the token may read, with their locations; with name, only those so named (case does not count)
          content:
            application/json:
              schema:
                type: array
                items:
                  $ref: '#/components/schemas/ObjectView'
        '400':
          description: A query parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/objects/{object}:
    get:
      tags:
      - objects
      operationId: objects_get
      parameters:
      - name: object
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The object
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ObjectView'
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such object
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
    delete:
      tags:
      - objects
      operationId: objects_delete
      parameters:
      - name: object
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '204':
          description: Deleted
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such object
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/objects/{object}/detector:
    get:
      tags:
      - detectors
      operationId: detectors_get
      parameters:
      - name: object
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The newest detector's summary
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/DetectorSummary'
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such object, or not trained yet
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/objects/{object}/detector/train:
    post:
      tags:
      - detectors
      operationId: detectors_train
      parameters:
      - name: object
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/TrainRequest'
        required: true
      responses:
        '200':
          description: Trained and stored as the newest version
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/DetectorSummary'
        '400':
          description: A path parameter does not parse; Malformed JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such object
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not application/json
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Samples missing for a view, or invalid C
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: The worker queue is full
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/objects/{object}/location:
    get:
      tags:
      - objects
      operationId: objects_location
      parameters:
      - name: object
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: from_x
        in: query
        description: The asking person's position (metres, site frame); give both or neither.
        required: false
        schema:
          type:
          - number
          - 'null'
          format: double
          maximum: 10000
          minimum: -10000
      - name: from_y
        in: query
        required: false
        schema:
          type:
          - number
          - 'null'
          format: double
          maximum: 10000
          minimum: -10000
      - name: heading_deg
        in: query
        description: 'Where the person faces: 0 = +y, 90 = +x, clockwise. Defaults to 0.'
        required: false
        schema:
          type:
          - number
          - 'null'
          format: double
          maximum: 360
          minimum: -360
      responses:
        '200':
          description: The object's freshest location, with directions when from_x and from_y are given
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/LocationView'
        '400':
          description: A path parameter does not parse; A query parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such object, or never located
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Only one of from_x, from_y given, or not finite
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/objects/{object}/proposals:
    get:
      tags:
      - teaching
      operationId: teaching_list_proposals
      parameters:
      - name: object
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: Pending proposals, newest first
          content:
            application/json:
              schema:
                type: array
                items:
                  $ref: '#/components/schemas/ProposalView'
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such object
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/objects/{object}/proposals/{proposal}:
    delete:
      tags:
      - teaching
      operationId: teaching_reject_proposal
      parameters:
      - name: object
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: proposal
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '204':
          description: Rejected and removed
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such object or proposal
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/objects/{object}/proposals/{proposal}/accept:
    post:
      tags:
      - teaching
      operationId: teaching_accept_proposal
      parameters:
      - name: object
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: proposal
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        description: Optional; without a body the suggested view is used
        content:
          application/json:
            schema:
              oneOf:
              - type: 'null'
              - $ref: '#/components/schemas/AcceptRequest'
      responses:
        '201':
          description: Stored as the object's positive sample and removed from the proposals; its sample counts
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SampleCounts'
        '400':
          description: A path parameter does not parse; Malformed JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such object or proposal
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not application/json
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: The JSON is not of the schema's shape, or a field is invalid
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/objects/{object}/proposals/{proposal}/image:
    get:
      tags:
      - teaching
      operationId: teaching_proposal_image
      parameters:
      - name: object
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: proposal
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The proposed crop
          content:
            image/png: {}
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such object or proposal
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/objects/{object}/reference:
    get:
      tags:
      - objects
      operationId: references_get
      parameters:
      - name: object
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: Where the reference tag is fixed
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ReferenceTag'
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such object, or it is not a reference tag
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
    put:
      tags:
      - objects
      operationId: references_put
      parameters:
      - name: object
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/PutReference'
        required: true
      responses:
        '200':
          description: The object is a reference tag at (x, y); its readings now measure reader drift
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ReferenceTag'
        '400':
          description: A path parameter does not parse; Malformed JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such object
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not application/json
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: A position off the site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
    delete:
      tags:
      - objects
      operationId: references_delete
      parameters:
      - name: object
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '204':
          description: The object is an ordinary object again
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such object, or it is not a reference tag
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/objects/{object}/samples:
    post:
      tags:
      - detectors
      operationId: detectors_add_samples
      parameters:
      - name: object
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        description: 'multipart/form-data: `label` (frontal, side or negative) then one or more `image` parts (PNG or JPEG); positives are resized to the window, negatives may be whole scenes'
        content:
          multipart/form-data:
            schema:
              type: string
        required: true
      responses:
        '201':
          description: Stored; the object's sample counts
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SampleCounts'
        '400':
          description: Malformed multipart body
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such object
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not multipart, or an image neither PNG nor JPEG
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Missing or unknown label, no image, corrupt image
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sites:
    get:
      tags:
      - sites
      operationId: sites_list
      responses:
        '200':
          description: All sites
          content:
            application/json:
              schema:
                type: array
                items:
                  $ref: '#/components/schemas/SiteView'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
    post:
      tags:
      - sites
      operationId: sites_create
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/CreateSite'
        required: true
      responses:
        '201':
          description: Site created
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SiteView'
        '400':
          description: Malformed JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Name taken
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not application/json
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid field
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sites/import:
    post:
      tags:
      - sites
      operationId: sites_import
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/SiteDocument'
        required: true
      responses:
        '201':
          description: A new site made from the document
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ImportedView'
        '400':
          description: Malformed JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: A site of this name exists; nothing was imported
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: An invalid item, named by its path; nothing was imported
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sites/{site}:
    get:
      tags:
      - sites
      operationId: sites_get
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SiteView'
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
    delete:
      tags:
      - sites
      operationId: sites_delete
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '204':
          description: Deleted with everything in it
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
    patch:
      tags:
      - sites
      operationId: sites_update
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/UpdateSite'
        required: true
      responses:
        '200':
          description: The updated site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SiteView'
        '400':
          description: A path parameter does not parse; Malformed JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Name taken
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not application/json
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid field
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sites/{site}/cameras:
    get:
      tags:
      - cameras
      operationId: cameras_list
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The site's cameras
          content:
            application/json:
              schema:
                type: array
                items:
                  $ref: '#/components/schemas/Camera'
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
    post:
      tags:
      - cameras
      operationId: cameras_create
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/CreateCamera'
        required: true
      responses:
        '201':
          description: Camera created
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Camera'
        '400':
          description: A path parameter does not parse; Malformed JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Name taken in the site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not application/json
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid intrinsics, rotation or size
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sites/{site}/captures:
    post:
      tags:
      - captures
      operationId: captures_create
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/CreateCapture'
        required: true
      responses:
        '202':
          description: 'Recording: readings of the tag arriving in the window are averaged'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/CaptureView'
        '400':
          description: A path parameter does not parse; Malformed JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not application/json
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid field
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sites/{site}/captures/{capture}:
    get:
      tags:
      - captures
      operationId: captures_get
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: capture
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The capture
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/CaptureView'
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site or capture
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sites/{site}/devices:
    get:
      tags:
      - devices
      operationId: devices_list
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The site's devices with their status
          content:
            application/json:
              schema:
                type: array
                items:
                  $ref: '#/components/schemas/DeviceView'
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
    post:
      tags:
      - devices
      operationId: devices_create
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/CreateDevice'
        required: true
      responses:
        '201':
          description: Device created; an enabled LLRP device is connected to at once
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/DeviceView'
        '400':
          description: A path parameter does not parse; Malformed JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Name taken in the site, or MQTT topic taken by another device
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not application/json
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid kind, host, antenna, MQTT topic or unknown reader; an LLRP host outside the allowed device networks; too many devices
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sites/{site}/export:
    get:
      tags:
      - sites
      operationId: sites_export
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The site and everything in it, as POST /api/v1/sites/import takes it
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SiteDocument'
        '400':
          description: The site id is not an integer
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sites/{site}/fingerprints:
    get:
      tags:
      - fingerprints
      operationId: fingerprints_list
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: survey
        in: query
        description: Only fingerprints of this survey.
        required: false
        schema:
          type:
          - string
          - 'null'
      responses:
        '200':
          description: 'The survey: JSON, or with `Accept: text/csv` the CSV that the import takes back; both import as they are'
          content:
            application/json:
              schema:
                type: array
                items:
                  $ref: '#/components/schemas/Fingerprint'
            text/csv:
              schema:
                type: string
        '400':
          description: A path parameter does not parse; A query parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
    post:
      tags:
      - fingerprints
      operationId: fingerprints_create
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/FingerprintInput'
        required: true
      responses:
        '201':
          description: Fingerprint stored
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Fingerprint'
        '400':
          description: A path parameter does not parse; Malformed JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not application/json
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid field or unknown reader
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sites/{site}/fingerprints/evaluation:
    get:
      tags:
      - fingerprints
      operationId: fingerprints_evaluation
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: k
        in: query
        description: Neighbours; defaults to the site's k.
        required: false
        schema:
          type:
          - integer
          - 'null'
          maximum: 100
          minimum: 1
      - name: weighting
        in: query
        description: '`idw`, `uniform` or `paper`; defaults to the site''s.'
        required: false
        schema:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/Weighting'
      responses:
        '200':
          description: Leave-one-out errors
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/EvaluationView'
        '400':
          description: A path parameter does not parse; A query parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid parameter or too few positions
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sites/{site}/fingerprints/import:
    post:
      tags:
      - fingerprints
      operationId: fingerprints_import
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        description: A JSON array of fingerprints, or CSV with header x,y,z,survey,<reader>,…
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/FingerprintRows'
          text/csv:
            schema:
              type: string
        required: true
      responses:
        '201':
          description: All rows imported
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ImportSummary'
        '400':
          description: Malformed body
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Neither JSON nor CSV
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: A row is invalid; nothing was imported
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sites/{site}/fingerprints/{fingerprint}:
    delete:
      tags:
      - fingerprints
      operationId: fingerprints_delete
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: fingerprint
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '204':
          description: Deleted
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site or fingerprint
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sites/{site}/floorplan:
    get:
      tags:
      - sites
      operationId: floorplan_get
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The plan as it was sent
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/FloorPlanDocument'
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site, or no plan yet
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
    put:
      tags:
      - sites
      operationId: floorplan_put
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/FloorPlanDocument'
        required: true
      responses:
        '200':
          description: The plan, stored and in force
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/FloorPlanDocument'
        '400':
          description: Not JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Over 1 MiB
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not application/json
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Not a FeatureCollection of LineStrings, named Polygons and named Points; a ring not closed; a name used twice; a position off the site's floor
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sites/{site}/locate:
    post:
      tags:
      - locate
      operationId: locate_locate
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/LocateRequest'
        required: true
      responses:
        '200':
          description: The WKNN fix
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/LocateResponse'
        '400':
          description: A path parameter does not parse; Malformed JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not application/json
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid RSSI, unknown reader, or location unknown
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sites/{site}/objects:
    get:
      tags:
      - objects
      operationId: objects_list
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: name
        in: query
        description: Only objects with this name; case does not count.
        required: false
        schema:
          type:
          - string
          - 'null'
      responses:
        '200':
          description: Objects with their locations
          content:
            application/json:
              schema:
                type: array
                items:
                  $ref: '#/components/schemas/ObjectView'
        '400':
          description: A path parameter does not parse; A query parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
    post:
      tags:
      - objects
      operationId: objects_create
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/CreateObject'
        required: true
      responses:
        '201':
          description: Object created
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ObjectView'
        '400':
          description: A path parameter does not parse; Malformed JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Name or tag taken in the site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not application/json
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid field
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sites/{site}/readers:
    get:
      tags:
      - readers
      operationId: readers_list
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The site's readers
          content:
            application/json:
              schema:
                type: array
                items:
                  $ref: '#/components/schemas/Reader'
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
    post:
      tags:
      - readers
      operationId: readers_create
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/CreateReader'
        required: true
      responses:
        '201':
          description: Reader created
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Reader'
        '400':
          description: A path parameter does not parse; Malformed JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Name taken in the site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not application/json
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid field
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sites/{site}/readers/{reader}:
    delete:
      tags:
      - readers
      operationId: readers_delete
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: reader
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '204':
          description: Deleted; fingerprints keep their values but the survey ignores them
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site or reader
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sites/{site}/readings:
    post:
      tags:
      - readings
      operationId: readings_post
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ReadingsBatch'
        required: true
      responses:
        '202':
          description: Readings accepted
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ReadingsAccepted'
        '400':
          description: Malformed JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Too many readings
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not application/json
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid EPC or RSSI, unknown reader, or a timestamp more than 5 s ahead; nothing was accepted
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: 'In a cluster: the readings could not be passed to the instance that runs the site; retry after the Retry-After seconds'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sites/{site}/readings/impinj:
    post:
      tags:
      - readings
      operationId: impinj_post
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        description: A JSON array of Impinj IoT events (webhook), or NDJSON (HTTP stream); each event's hostname picks the device
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ImpinjEvents'
          application/x-ndjson:
            schema:
              type: string
        required: true
      responses:
        '202':
          description: Events accepted
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ImpinjAccepted'
        '400':
          description: Not JSON / NDJSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not application/json
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: An invalid EPC, an RSSI out of range or a timestamp more than 5 s ahead; nothing was accepted
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sites/{site}/stream:
    get:
      tags:
      - stream
      operationId: stream_stream
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '101':
          description: 'WebSocket of JSON events, location and frame: the latest of each object and camera, at most at the server''s stream rate'
        '400':
          description: Not a WebSocket upgrade
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: This address has as many streams open as it may
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: The server has as many streams open as it serves
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sites/{site}/tune:
    post:
      tags:
      - sites
      operationId: sites_tune
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The best settings found, applied, with the error before and after
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/TuneReport'
        '400':
          description: A path parameter does not parse
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: No survey to tune on
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /healthz:
    get:
      tags:
      - health
      operationId: health_healthz
      responses:
        '200':
          description: The server is up and its database answers
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
  /metrics:
    get:
      tags:
      - health
      operationId: health_metrics
      responses:
        '200':
          description: Prometheus text exposition
          content:
            text/plain:
              schema:
                type: string
        '401':
          description: No token, or an unknown or revoked one (once any token exists)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The token's role may not do this, a device token for another site, or a foreign Origin or Host
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests from this address or token; retry after Retry-After seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
components:
  schemas:
    AcceptRequest:
      type: object
      properties:
        label:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/ProposedView'
            description: The view to store the crop as; absent = the one the proposal suggests.
      additionalProperties: false
    AppliedSettings:
      type: object
      description: The settings `tune` applied.
      required:
      - method
      - k
      - weighting
      - missing
      - default_rssi_dbm
      - change_db
      properties:
        change_db:
          type: number
          format: double
          description: The tracker's RSSI change threshold, dB.
        default_rssi_dbm:
          type: number
          format: double
        k:
          type: integer
          format: int64
        method:
          $ref: '#/components/schemas/LocateMethod'
        missing:
          $ref: '#/components/schemas/MissingMode'
        weighting:
          $ref: '#/components/schemas/Weighting'
    BoxInput:
      type: object
      description: A box on the frame's RGB image, pixels from its top-left corner.
      required:
      - x
      - y
      - width
      - height
      properties:
        height:
          type: integer
          format: int64
          minimum: 4
        width:
          type: integer
          format: int64
          minimum: 4
        x:
          type: integer
          format: int64
        y:
          type: integer
          format: int64
      additionalProperties: false
    Camera:
      type: object
      description: A calibrated RGB-D camera of a site.
      required:
      - id
      - site_id
      - name
      - width
      - height
      - intrinsics
      - world_to_camera
      - depth_scale_m
      - created_at
      properties:
        created_at:
          type: string
          format: date-time
        depth_scale_m:
          type: number
          format: double
          description: Metres per depth unit (0.001 for Kinect millimetres).
        height:
          type: integer
          format: int32
          minimum: 0
        id:
          type: integer
          format: int64
        intrinsics:
          $ref: '#/components/schemas/CameraIntrinsics'
        name:
          type: string
        site_id:
          type: integer
          format: int64
        width:
          type: integer
          format: int32
          minimum: 0
        world_to_camera:
          $ref: '#/components/schemas/WorldToCamera'
    CameraDocument:
      type: object
      required:
      - name
      - width
      - height
      - intrinsics
      - world_to_camera
      - depth_scale_m
      properties:
        depth_scale_m:
          type: number
          format: double
          maximum: 1
          minimum: 1e-6
        height:
          type: integer
          format: int32
          maximum: 4096
          minimum: 16
        intrinsics:
          $ref: '#/components/schemas/CameraIntrinsics'
        name:
          $ref: '#/components/schemas/Name'
        width:
          type: integer
          format: int32
          maximum: 4096
          minimum: 16
        world_to_camera:
          $ref: '#/components/schemas/WorldToCamera'
      additionalProperties: false
    CameraIntrinsics:
      type: object
      description: Pinhole intrinsics in pixels with optional Brown-Conrady distortion [k1, k2, p1, p2, k3].
      required:
      - fx
      - fy
      - cx
      - cy
      properties:
        cx:
          type: number
          format: double
        cy:
          type: number
          format: double
        distortion:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: '[k1, k2, p1, p2, k3].'
          maxItems: 5
          minItems: 5
        fx:
          type: number
          format: double
          exclusiveMinimum: 0
        fy:
          type: number
          format: double
          exclusiveMinimum: 0
      additionalProperties: false
    Capture:
      type: object
      required:
      - id
      - site_id
      - epc
      - x
      - y
      - z
      - survey
      - duration_ms
      - status
      - reads
      - started_at
      properties:
        duration_ms:
          type: integer
          format: int64
        epc:
          type: string
        error:
          type:
          - string
          - 'null'
          description: Why a capture failed, in words.
        fingerprint_id:
          type:
          - integer
          - 'null'
          format: int64
        id:
          type: integer
          format: int64
        reads:
          type: integer
          format: int64
        site_id:
          type: integer
          format: int64
        started_at:
          type: string
          format: date-time
        status:
          $ref: '#/components/schemas/CaptureStatus'
        survey:
          type: string
        x:
          type: number
          format: double
        y:
          type: number
          format: double
        z:
          type: number
          format: double
    CaptureStatus:
      type: string
      enum:
      - recording
      - done
      - failed
    CaptureView:
      allOf:
      - $ref: '#/components/schemas/Capture'
      - type: object
        properties:
          fingerprint:
            oneOf:
            - type: 'null'
            - $ref: '#/components/schemas/Fingerprint'
      description: A capture with its live read count and, once done, the fingerprint it made.
    ConnectionState:
      type: string
      enum:
      - connecting
      - connected
      - error
      - disabled
      - waiting
      - receiving
      - silent
    CreateCamera:
      type: object
      required:
      - name
      - width
      - height
      - intrinsics
      - world_to_camera
      properties:
        depth_scale_m:
          type:
          - number
          - 'null'
          format: double
          maximum: 1
          minimum: 1e-6
        height:
          type: integer
          format: int32
          maximum: 4096
          minimum: 16
        intrinsics:
          $ref: '#/components/schemas/CameraIntrinsics'
        name:
          $ref: '#/components/schemas/Name'
        width:
          type: integer
          format: int32
          maximum: 4096
          minimum: 16
        world_to_camera:
          $ref: '#/components/schemas/WorldToCamera'
      additionalProperties: false
    CreateCapture:
      type: object
      required:
      - epc
      - x
      - y
      properties:
        duration_ms:
          type:
          - integer
          - 'null'
          format: int64
          maximum: 60000
          minimum: 10
        epc:
          $ref: '#/components/schemas/Epc'
        survey:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/Name'
        x:
          type: number
          format: double
          maximum: 10000.001
          minimum: -0.001
        y:
          type: number
          format: double
          maximum: 10000.001
          minimum: -0.001
        z:
          type:
          - number
          - 'null'
          format: double
      additionalProperties: false
    CreateDevice:
      type: object
      required:
      - name
      - kind
      - antennas
      properties:
        antennas:
          type: object
          description: Antenna id as the reader numbers it -> one of the site's reader names.
          additionalProperties:
            type: string
          propertyNames:
            type: string
        enabled:
          type:
          - boolean
          - 'null'
        host:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/Name'
            description: The reader's address; for `impinj-iot`, the `hostname` its events carry (defaults to the name).
        kind:
          type: string
          description: '`llrp` (tagsight connects to it) or `impinj-iot` (it posts events to tagsight).'
          pattern: ^(llrp|impinj-iot)$
        mqtt_topic:
          type:
          - string
          - 'null'
          description: |-
            For an `impinj-iot` reader in MQTT mode: the topic it publishes its events to, on the
            broker of `--mqtt-url`. No wildcards; unique among devices.
          maxLength: 256
          minLength: 1
          pattern: ^[^+#]+$
        name:
          $ref: '#/components/schemas/Name'
        port:
          type:
          - integer
          - 'null'
          format: int32
          minimum: 0
      additionalProperties: false
    CreateObject:
      type: object
      required:
      - name
      - tags
      - width_m
      - height_m
      properties:
        height_m:
          type: number
          format: double
          maximum: 100
          minimum: 0.01
        name:
          $ref: '#/components/schemas/Name'
        tags:
          type: array
          items:
            $ref: '#/components/schemas/Epc'
          minItems: 1
          uniqueItems: true
        width_m:
          type: number
          format: double
          maximum: 100
          minimum: 0.01
        window:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/WindowInput'
      additionalProperties: false
    CreateReader:
      type: object
      required:
      - name
      - x
      - y
      - z
      properties:
        name:
          $ref: '#/components/schemas/Name'
          description: Unique in the site; readings and fingerprints name readers by it.
        x:
          type: number
          format: double
        y:
          type: number
          format: double
        z:
          type: number
          format: double
      additionalProperties: false
    CreateSite:
      type: object
      required:
      - name
      - width_m
      - length_m
      properties:
        change_db:
          type:
          - number
          - 'null'
          format: double
          description: The tracker's RSSI change threshold, dB; absent = the tracker's default.
          maximum: 30
          minimum: 0.5
        default_rssi_dbm:
          type:
          - number
          - 'null'
          format: double
          description: RSSI standing for "not heard" in `fill` mode (the paper's -90 dBm).
          maximum: 0
          minimum: -120
        delta_m:
          type:
          - number
          - 'null'
          format: double
          description: Fixed RoS half-width; null or absent = derived from the survey by leave-one-out.
          maximum: 10000
          minimum: 0.01
        k:
          type:
          - integer
          - 'null'
          format: int64
          description: Neighbours averaged by WKNN.
          maximum: 100
          minimum: 1
        length_m:
          type: number
          format: double
          maximum: 10000
          minimum: 0.1
        method:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/LocateMethod'
            description: |-
              `wknn` (default: weighted k nearest reference points) or `field` (the interpolated
              per-reader field, located by maximum likelihood on a fine grid).
        missing:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/MissingMode'
            description: '`penalty` (default: compare shared readers, penalise one-sided ones) or `fill`.'
        name:
          $ref: '#/components/schemas/Name'
        weighting:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/Weighting'
            description: '`idw` (default), `uniform` or `paper`.'
        width_m:
          type: number
          format: double
          maximum: 10000
          minimum: 0.1
        window_ms:
          type:
          - integer
          - 'null'
          format: int64
          maximum: 600000
          minimum: 1
      additionalProperties: false
    DetectionView:
      type: object
      required:
      - object_id
      - x
      - y
      - z
      - error_m
      - source
      - score
      - probability
      - confidence
      - bbox
      - ros1
      properties:
        bbox:
          $ref: '#/components/schemas/RectView'
        confidence:
          type: number
          format: double
          description: |-
            The probability that this fix is the object, given the detector, the RFID estimate and
            the depth check.
        error_m:
          type: number
          format: double
        object_id:
          type: integer
          format: int64
        probability:
          type: number
          format: double
          description: The detector's calibrated probability that the box holds the object.
        ros1:
          $ref: '#/components/schemas/RectView'
        ros2:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/RectView'
        score:
          type: number
          format: float
        source:
          $ref: '#/components/schemas/FixSource'
          description: '`depth` or `rgb`: a frame''s fixes are never `rfid`.'
        x:
          type: number
          format: double
        y:
          type: number
          format: double
        z:
          type: number
          format: double
    DetectorDocument:
      type: object
      description: 'An object''s newest trained detector: the model as the detector service stores it.'
      required:
      - object
      - model
      - summary
      properties:
        model:
          type: object
        object:
          type: string
          description: The name of the object in `objects` it detects.
        summary:
          type: object
      additionalProperties: false
    DetectorSummary:
      type: object
      description: A trained detector as shown, and as stored beside its model.
      required:
      - object_id
      - version
      - window
      - views
      - trained_at
      properties:
        held_out:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/HeldOutSummary'
            description: Absent for detectors trained before held-out scores were kept.
        object_id:
          type: integer
          format: int64
        pyramid:
          $ref: '#/components/schemas/Pyramid'
          description: Absent for detectors trained before the fast pyramid existed (they are exact).
        trained_at:
          type: string
          format: date-time
        version:
          type: integer
          format: int64
        views:
          $ref: '#/components/schemas/Views'
        window:
          type: array
          items:
            type: integer
            minimum: 0
    DeviceDocument:
      type: object
      description: 'A device as exported: what it is and where, never a credential.'
      required:
      - name
      - kind
      - port
      - antennas
      - enabled
      properties:
        antennas:
          type: object
          description: Antenna id -> reader name.
          additionalProperties:
            type: string
          propertyNames:
            type: string
        enabled:
          type: boolean
        host:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/Name'
        kind:
          type: string
          pattern: ^(llrp|impinj-iot)$
        mqtt_topic:
          type:
          - string
          - 'null'
          description: The MQTT topic of an `impinj-iot` device in MQTT mode.
          maxLength: 256
          minLength: 1
          pattern: ^[^+#]+$
        name:
          $ref: '#/components/schemas/Name'
        port:
          type: integer
          format: int32
          maximum: 65535
          minimum: 1
      additionalProperties: false
    DeviceStatus:
      type: object
      required:
      - status
      - reads_total
      - reads_per_s
      - unknown_epc_reads
      properties:
        last_error:
          type:
          - string
          - 'null'
        last_report_at:
          type:
          - string
          - 'null'
          format: date-time
        reads_per_s:
          type: number
          format: double
        reads_total:
          type: integer
          format: int64
          minimum: 0
        status:
          $ref: '#/components/schemas/ConnectionState'
        unknown_epc_reads:
          type: integer
          format: int64
          description: |-
            Reads of EPCs that no object of the site carries: a tag registered with a typo, or one
            not registered yet, shows up here.
          minimum: 0
    DeviceView:
      allOf:
      - $ref: '#/components/schemas/DeviceStatus'
      - type: object
        required:
        - id
        - site_id
        - name
        - kind
        - antennas
        - enabled
        - created_at
        properties:
          antennas:
            type: object
            additionalProperties:
              type: string
            propertyNames:
              type: string
          created_at:
            type: string
            format: date-time
          enabled:
            type: boolean
          host:
            type:
            - string
            - 'null'
          id:
            type: integer
            format: int64
          kind:
            type: string
          mqtt_topic:
            type:
            - string
            - 'null'
            description: The MQTT topic an `impinj-iot` device publishes to; null when it posts by HTTP.
          name:
            type: string
          port:
            type:
            - integer
            - 'null'
            format: int32
            description: The port tagsight dials; null for an `impinj-iot` device, which tagsight never dials.
            minimum: 0
          site_id:
            type: integer
            format: int64
          webhook_path:
            type:
            - string
            - 'null'
            description: Where an `impinj-iot` device posts its events (its webhook URL's path); null for LLRP.
    Epc:
      type: string
      pattern: '^[\t\n\u000B\u000C\r \u0085\u00A0\u1680\u2000-\u200A\u2028\u2029\u202F\u205F\u3000]*(?:[-: \t]*[0-9A-Fa-f]){1,128}[-: \t]*[\t\n\u000B\u000C\r \u0085\u00A0\u1680\u2000-\u200A\u2028\u2029\u202F\u205F\u3000]*$'
    EvaluationView:
      type: object
      description: |-
        Leave-one-out over positions: each position is located with every fingerprint taken there
        held out.
      required:
      - rmse_m
      - mean_m
      - p50_m
      - p90_m
      - max_m
      - unlocated
      - points
      properties:
        max_m:
          type: number
          format: double
        mean_m:
          type: number
          format: double
        p50_m:
          type: number
          format: double
        p90_m:
          type: number
          format: double
        points:
          type: array
          items:
            $ref: '#/components/schemas/PointErrorView'
        rmse_m:
          type: number
          format: double
        unlocated:
          type: integer
          description: Points that could not be located once held out (too few shared readers).
          minimum: 0
    Fingerprint:
      type: object
      description: One reference point of a survey.
      required:
      - id
      - site_id
      - x
      - y
      - z
      - survey
      - rssi
      - created_at
      properties:
        created_at:
          type: string
          format: date-time
        id:
          type: integer
          format: int64
        rssi:
          type: object
          additionalProperties:
            type:
            - number
            - 'null'
            format: double
          propertyNames:
            type: string
        rssi_std:
          type:
          - object
          - 'null'
          additionalProperties:
            type:
            - number
            - 'null'
            format: double
          propertyNames:
            type: string
        samples:
          type:
          - integer
          - 'null'
          format: int64
        site_id:
          type: integer
          format: int64
        survey:
          type: string
        x:
          type: number
          format: double
        y:
          type: number
          format: double
        z:
          type: number
          format: double
    FingerprintDocument:
      type: object
      required:
      - x
      - y
      - z
      - survey
      - rssi
      properties:
        rssi:
          type: object
          additionalProperties:
            type:
            - number
            - 'null'
            maximum: 0
            minimum: -120
        rssi_std:
          type:
          - object
          - 'null'
          additionalProperties:
            type:
            - number
            - 'null'
            maximum: 120
            minimum: 0
        samples:
          type:
          - integer
          - 'null'
          format: int64
          maximum: 4294967295
          minimum: 0
        survey:
          $ref: '#/components/schemas/Name'
        x:
          type: number
          format: double
          maximum: 10000.001
          minimum: -0.001
        y:
          type: number
          format: double
          maximum: 10000.001
          minimum: -0.001
        z:
          type: number
          format: double
      additionalProperties: false
    FingerprintInput:
      type: object
      required:
      - x
      - y
      - rssi
      properties:
        rssi:
          type: object
          additionalProperties:
            type:
            - number
            - 'null'
            maximum: 0
            minimum: -120
        rssi_std:
          type:
          - object
          - 'null'
          additionalProperties:
            type:
            - number
            - 'null'
            maximum: 120
            minimum: 0
        samples:
          type:
          - integer
          - 'null'
          format: int64
          maximum: 4294967295
          minimum: 0
        survey:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/Name'
            description: Several surveys of one site (e.g. one per tag orientation) are matched together.
        x:
          type: number
          format: double
          maximum: 10000.001
          minimum: -0.001
        y:
          type: number
          format: double
          maximum: 10000.001
          minimum: -0.001
        z:
          type:
          - number
          - 'null'
          format: double
      additionalProperties: false
    FingerprintRows:
      type: array
      items:
        $ref: '#/components/schemas/ImportedFingerprint'
      minItems: 1
    FixSource:
      type: string
      enum:
      - rfid
      - depth
      - rgb
    FloorPlanDocument:
      type: object
      description: 'A site''s floor plan: a GeoJSON FeatureCollection in site metres.'
      required:
      - type
      - features
      properties:
        features:
          type: array
          items:
            $ref: '#/components/schemas/FloorPlanFeature'
          maxItems: 2000
        type:
          type: string
          pattern: ^FeatureCollection$
      example:
        features:
        - geometry:
            coordinates:
            - - - 0
                - 0
              - - 4
                - 0
              - - 4
                - 2
              - - 0
                - 2
              - - 0
                - 0
            type: Polygon
          properties:
            name: living room
          type: Feature
        - geometry:
            coordinates:
            - 2
            - 1
            type: Point
          properties:
            name: sofa
          type: Feature
        - geometry:
            coordinates:
            - - 0
              - 2
            - - 3
              - 2
            type: LineString
          properties: {}
          type: Feature
        type: FeatureCollection
    FloorPlanFeature:
      type: object
      required:
      - type
      - geometry
      properties:
        geometry:
          oneOf:
          - type: object
            required:
            - type
            - coordinates
            properties:
              coordinates:
                type: array
                items:
                  type: number
                  maximum: 10000
                  minimum: 0
                maxItems: 2
                minItems: 2
              type:
                type: string
                enum:
                - Point
          - type: object
            required:
            - type
            - coordinates
            properties:
              coordinates:
                type: array
                items:
                  type: array
                  items:
                    type: number
                    maximum: 10000
                    minimum: 0
                  maxItems: 2
                  minItems: 2
                minItems: 2
              type:
                type: string
                enum:
                - LineString
          - type: object
            required:
            - type
            - coordinates
            properties:
              coordinates:
                type: array
                items:
                  type: array
                  items:
                    type: array
                    items:
                      type: number
                      maximum: 10000
                      minimum: 0
                    maxItems: 2
                    minItems: 2
                  minItems: 4
                minItems: 1
              type:
                type: string
                enum:
                - Polygon
        properties:
          type:
          - object
          - 'null'
          description: '`name` is required for zones and landmarks, unique among each (case does not count).'
        type:
          type: string
          pattern: ^Feature$
    FrameAccepted:
      type: object
      required:
      - frame_id
      properties:
        frame_id:
          type: integer
          format: int64
    FrameMode:
      type: string
      enum:
      - fused
      - rgb
      - rfid
    FrameResult:
      type: object
      description: A frame's result as answered and as stored.
      required:
      - frame_id
      - camera_id
      - status
      - mode
      - captured_at
      - timings_ms
      - detections
      properties:
        camera_id:
          type: integer
          format: int64
        captured_at:
          type: string
          format: date-time
        detections:
          type: array
          items:
            $ref: '#/components/schemas/DetectionView'
        error:
          type:
          - string
          - 'null'
        frame_id:
          type: integer
          format: int64
        mode:
          $ref: '#/components/schemas/FrameMode'
        status:
          $ref: '#/components/schemas/FrameStatus'
        timings_ms:
          $ref: '#/components/schemas/TimingsMs'
    FrameSampleCounts:
      type: object
      description: Samples cut from live frames, by how (each is also counted under its label).
      required:
      - drawn
      - proposal
      - heard_elsewhere
      properties:
        drawn:
          type: integer
          format: int64
          description: Boxes an operator drew on a frame.
        heard_elsewhere:
          type: integer
          format: int64
          description: Whole frames taken as negatives while the object's tag was heard out of the camera's view.
        proposal:
          type: integer
          format: int64
          description: RFID-assisted proposals an operator accepted.
    FrameSampleRequest:
      type: object
      required:
      - object
      - label
      - box
      properties:
        box:
          $ref: '#/components/schemas/BoxInput'
          description: Must lie inside the frame's image.
        label:
          $ref: '#/components/schemas/SampleLabel'
        object:
          type: integer
          format: int64
          description: The object the box shows (or, with `negative`, does not show).
      additionalProperties: false
    FrameStatus:
      type: string
      enum:
      - queued
      - done
      - failed
    Health:
      type: object
      required:
      - status
      properties:
        status:
          type: string
    HeldOutSummary:
      type: object
      description: |-
        How the detector did on samples held out of its training (grouped cross-validation), at the
        hit threshold chosen there.
      required:
      - positives
      - negatives
      - precision
      - recall
      - hit_threshold
      properties:
        hit_threshold:
          type: number
          format: float
          description: SVM score a window needs to count as a detection.
        negatives:
          type: integer
          minimum: 0
        positives:
          type: integer
          description: Held-out object windows (mirror images included) and other windows (mined ones included).
          minimum: 0
        precision:
          type: number
          format: double
        recall:
          type: number
          format: double
    ImpinjAccepted:
      type: object
      required:
      - accepted
      - unknown
      - ignored
      properties:
        accepted:
          type: integer
          minimum: 0
        ignored:
          type: integer
          description: Events that are not tag reads, or lack a field a tag read needs.
          minimum: 0
        unknown:
          type: integer
          description: Tag events whose hostname or antenna maps to no reader of the site (see its devices).
          minimum: 0
    ImpinjEvents:
      type: array
      items: {}
    ImportSummary:
      type: object
      required:
      - imported
      properties:
        imported:
          type: integer
          minimum: 0
    ImportedFingerprint:
      type: object
      description: |-
        A fingerprint as the import takes it: `FingerprintInput`'s fields, and the `id`, `site_id`
        and `created_at` of a listing, which are ignored, so that a listing imports as it is.
      required:
      - x
      - y
      - rssi
      properties:
        created_at:
          type:
          - string
          - 'null'
          format: date-time
          description: Ignored.
        id:
          type:
          - integer
          - 'null'
          format: int64
          description: Ignored.
        rssi:
          type: object
          additionalProperties:
            type:
            - number
            - 'null'
            maximum: 0
            minimum: -120
        rssi_std:
          type:
          - object
          - 'null'
          additionalProperties:
            type:
            - number
            - 'null'
            maximum: 120
            minimum: 0
        samples:
          type:
          - integer
          - 'null'
          format: int64
          maximum: 4294967295
          minimum: 0
        site_id:
          type:
          - integer
          - 'null'
          format: int64
          description: 'Ignored: the fingerprint goes to the site of the URL.'
        survey:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/Name'
        x:
          type: number
          format: double
          maximum: 10000.001
          minimum: -0.001
        y:
          type: number
          format: double
          maximum: 10000.001
          minimum: -0.001
        z:
          type:
          - number
          - 'null'
          format: double
      additionalProperties: false
    ImportedView:
      type: object
      description: The site an import made.
      required:
      - id
      - name
      - readers
      - fingerprints
      - objects
      - cameras
      - devices
      - detectors
      properties:
        cameras:
          type: integer
          minimum: 0
        detectors:
          type: integer
          minimum: 0
        devices:
          type: integer
          minimum: 0
        fingerprints:
          type: integer
          minimum: 0
        id:
          type: integer
          format: int64
        name:
          type: string
        objects:
          type: integer
          minimum: 0
        readers:
          type: integer
          minimum: 0
    LocateMethod:
      type: string
      enum:
      - wknn
      - field
    LocateRequest:
      type: object
      required:
      - rssi
      properties:
        k:
          type:
          - integer
          - 'null'
          maximum: 100
          minimum: 1
        rssi:
          type: object
          additionalProperties:
            type:
            - number
            - 'null'
            maximum: 0
            minimum: -120
        weighting:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/Weighting'
      additionalProperties: false
    LocateResponse:
      type: object
      required:
      - x
      - y
      - z
      - error_m
      - neighbors
      properties:
        error_m:
          type: number
          format: double
          description: Weighted spatial spread of the neighbours, metres.
        neighbors:
          type: array
          items:
            $ref: '#/components/schemas/NeighborView'
        x:
          type: number
          format: double
        y:
          type: number
          format: double
        z:
          type: number
          format: double
    LocationView:
      type: object
      required:
      - x
      - y
      - z
      - error_m
      - source
      - state
      - since
      - confidence
      - timestamp
      - age_s
      - phrase
      properties:
        age_s:
          type: number
          format: double
          description: Seconds since then, on the site's clock (the readings' own timestamps).
        bearing_deg:
          type:
          - number
          - 'null'
          format: double
        camera_id:
          type:
          - integer
          - 'null'
          format: int64
        clock:
          type:
          - integer
          - 'null'
          format: int32
          minimum: 0
        confidence:
          type: number
          format: double
          description: The probability that the object is within a metre of (x, y).
        distance_m:
          type:
          - number
          - 'null'
          format: double
        error_m:
          type: number
          format: double
          description: Radius that holds the object with probability 0.68.
        frame_id:
          type:
          - integer
          - 'null'
          format: int64
        near:
          type:
          - string
          - 'null'
          description: The nearest landmark within 1.5 m of (x, y); null without one.
        phrase:
          type: string
          description: |-
            What a screen reader says: zone, landmark, directions (with from_x and from_y), how
            sure and, when stale, how old.
        since:
          type: string
          format: date-time
          description: 'When the object''s current state began: for a still object, when it last stopped.'
        source:
          $ref: '#/components/schemas/FixSource'
        state:
          $ref: '#/components/schemas/MotionState'
        timestamp:
          type: string
          format: date-time
          description: When the newest evidence behind the answer was taken.
        x:
          type: number
          format: double
        y:
          type: number
          format: double
        z:
          type: number
          format: double
        zone:
          type:
          - string
          - 'null'
          description: The floor plan's zone that holds (x, y); null without one.
    MissingMode:
      type: string
      enum:
      - penalty
      - fill
    MotionState:
      type: string
      enum:
      - unknown
      - stationary
      - moving
    Name:
      type: string
      maxLength: 128
      pattern: ^[^\u0000-\u001F\u007F-\u009F]*[^\u0000-\u001F\u007F-\u009F\t\n\u000B\u000C\r \u0085\u00A0\u1680\u2000-\u200A\u2028\u2029\u202F\u205F\u3000][^\u0000-\u001F\u007F-\u009F]*$
    NeighborView:
      type: object
      required:
      - fingerprint_id
      - x
      - y
      - distance
      - weight
      properties:
        distance:
          type: number
          format: double
        fingerprint_id:
          type: integer
          format: int64
        weight:
          type: number
          format: double
        x:
          type: number
          format: double
        y:
          type: number
          format: double
    ObjectDocument:
      type: object
      required:
      - name
      - tags
      - width_m
      - height_m
      - window
      properties:
        height_m:
          type: number
          format: double
          maximum: 100
          minimum: 0.01
        name:
          $ref: '#/components/schemas/Name'
        reference:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/ReferenceDocument'
            description: Where the object is fixed, if it is a reference tag.
        tags:
          type: array
          items:
            $ref: '#/components/schemas/Epc'
          minItems: 1
          uniqueItems: true
        width_m:
          type: number
          format: double
          maximum: 100
          minimum: 0.01
        window:
          $ref: '#/components/schemas/WindowDocument'
      additionalProperties: false
    ObjectView:
      allOf:
      - type: object
      - type: object
        properties:
          location:
            oneOf:
            - type: 'null'
            - $ref: '#/components/schemas/LocationView'
    PointErrorView:
      type: object
      required:
      - id
      - x
      - y
      - est_x
      - est_y
      - error_m
      properties:
        error_m:
          type: number
          format: double
        est_x:
          type: number
          format: double
        est_y:
          type: number
          format: double
        id:
          type: integer
          format: int64
        x:
          type: number
          format: double
        y:
          type: number
          format: double
    Problem:
      type: object
      description: RFC 9457 problem details.
      required:
      - type
      - title
      - status
      - detail
      properties:
        detail:
          type: string
        status:
          type: integer
          format: int32
          minimum: 0
        title:
          type: string
        type:
          type: string
    ProposalView:
      type: object
      description: A pending proposal as listed.
      required:
      - id
      - object_id
      - camera_id
      - frame_id
      - view
      - box
      - image_url
      - captured_at
      - created_at
      properties:
        box:
          $ref: '#/components/schemas/SampleBox'
        camera_id:
          type: integer
          format: int64
        captured_at:
          type: string
          format: date-time
        created_at:
          type: string
          format: date-time
        frame_id:
          type: integer
          format: int64
        id:
          type: integer
          format: int64
        image_url:
          type: string
          description: Where the crop is served (PNG).
        object_id:
          type: integer
          format: int64
        view:
          $ref: '#/components/schemas/ProposedView'
          description: The view the crop's shape suggests; accepting stores it under this label unless told.
    ProposedView:
      type: string
      enum:
      - frontal
      - side
    PutReference:
      type: object
      required:
      - x
      - y
      properties:
        x:
          type: number
          format: double
          description: Where the tag is fixed, in site metres.
          maximum: 200
          minimum: 0
        y:
          type: number
          format: double
          maximum: 200
          minimum: 0
      additionalProperties: false
    Pyramid:
      type: string
      description: |-
        How the detector's pyramid levels are computed: `exact` (OpenCV's, bit for bit) or `fast`
        (one exact octave, the levels between approximated; several times faster).
      enum:
      - exact
      - fast
    Reader:
      type: object
      description: A fixed antenna at world position (x, y, z) metres.
      required:
      - id
      - site_id
      - name
      - x
      - y
      - z
      properties:
        id:
          type: integer
          format: int64
        name:
          type: string
        site_id:
          type: integer
          format: int64
        x:
          type: number
          format: double
        y:
          type: number
          format: double
        z:
          type: number
          format: double
    ReaderDocument:
      type: object
      required:
      - name
      - x
      - y
      - z
      properties:
        name:
          $ref: '#/components/schemas/Name'
        x:
          type: number
          format: double
        y:
          type: number
          format: double
        z:
          type: number
          format: double
      additionalProperties: false
    ReaderOffsetView:
      type: object
      description: One reader's drift as the reference tags measure it.
      required:
      - reader
      - offset_db
      - residuals
      - applied
      properties:
        applied:
          type: boolean
          description: |-
            Whether live readings are corrected by it: once enough reads are in, and while the
            offset stays plausible (a larger one means a moved tag or a changed antenna).
        offset_db:
          type: number
          format: double
          description: |-
            Live RSSI minus the survey's at the reference tags (median of recent reads): positive
            when the reader now hears louder than on the survey day.
        reader:
          type: string
        residuals:
          type: integer
          description: Reference reads behind the estimate (the most recent are kept).
          minimum: 0
    ReadingInput:
      type: object
      required:
      - epc
      - reader
      - rssi_dbm
      properties:
        channel_index:
          type:
          - integer
          - 'null'
          format: int32
          description: The RF channel the reader hopped to (0-based), where it reports one.
          maximum: 65535
          minimum: 0
        doppler_hz:
          type:
          - number
          - 'null'
          format: double
          description: 'The reader''s Doppler estimate, Hz: a moving tag shifts it, which ends stillness.'
          maximum: 2048
          minimum: -2048
        epc:
          $ref: '#/components/schemas/Epc'
        phase_rad:
          type:
          - number
          - 'null'
          format: double
          description: 'The backscatter phase, radians: readers report [0, 2π); up to 6.3 is taken.'
          maximum: 6.3
          minimum: 0
        reader:
          type: string
          description: Reader name.
        rssi_dbm:
          type: number
          format: double
          maximum: 0
          minimum: -120
        timestamp:
          type:
          - string
          - 'null'
          format: date-time
          description: When the reader saw the tag (RFC 3339); defaults to arrival. Windows use this clock.
      additionalProperties: false
    ReadingsAccepted:
      type: object
      required:
      - accepted
      - unknown_epc
      - dropped
      properties:
        accepted:
          type: integer
          description: |-
            Readings of the site's objects' tags that their tracks used; in a cluster, on an
            instance that passed the batch to the site's owner, every reading of an object's tag.
          minimum: 0
        dropped:
          type: integer
          description: 'Readings not used: late for a moving track''s window.'
          minimum: 0
        unknown_epc:
          type: integer
          description: Readings of tags that belong to no object (recorded only by survey captures).
          minimum: 0
    ReadingsBatch:
      type: object
      required:
      - readings
      properties:
        readings:
          type: array
          items:
            $ref: '#/components/schemas/ReadingInput'
          maxItems: 10000
      additionalProperties: false
    RectView:
      type: object
      required:
      - x
      - y
      - w
      - h
      properties:
        h:
          type: integer
          format: int32
        w:
          type: integer
          format: int32
        x:
          type: integer
          format: int32
        y:
          type: integer
          format: int32
    ReferenceDocument:
      type: object
      required:
      - x
      - y
      properties:
        x:
          type: number
          format: double
        y:
          type: number
          format: double
      additionalProperties: false
    ReferenceTag:
      type: object
      required:
      - object_id
      - x
      - y
      - created_at
      properties:
        created_at:
          type: string
          format: date-time
        object_id:
          type: integer
          format: int64
        x:
          type: number
          format: double
        y:
          type: number
          format: double
    SampleBox:
      type: object
      description: A pixel box on a frame's RGB image, as requested (not yet checked against the frame).
      required:
      - x
      - y
      - width
      - height
      properties:
        height:
          type: integer
          format: int64
        width:
          type: integer
          format: int64
        x:
          type: integer
          format: int64
        y:
          type: integer
          format: int64
    SampleCounts:
      type: object
      description: Sample counts of an object per label, and how many of them came from live frames.
      required:
      - frontal
      - side
      - negative
      - from_frames
      properties:
        from_frames:
          $ref: '#/components/schemas/FrameSampleCounts'
        frontal:
          type: integer
          format: int64
        negative:
          type: integer
          format: int64
        side:
          type: integer
          format: int64
    SampleLabel:
      type: string
      enum:
      - frontal
      - side
      - negative
    ScoreView:
      type: object
      description: One setting's score on the site's surveys.
      required:
      - mean_m
      - located
      - total
      properties:
        located:
          type: integer
          minimum: 0
        mean_m:
          type: number
          format: double
          description: Mean error, an unlocated point counting as half the survey's extent, m.
        p50_m:
          type:
          - number
          - 'null'
          format: double
          description: |-
            Median error of the located points, m.
            Null when no point could be located.
        total:
          type: integer
          minimum: 0
    Site:
      type: object
      description: A surveyed floor. `delta_m` is the fixed RoS half-width, or null when derived from the survey.
      required:
      - id
      - name
      - width_m
      - length_m
      - default_rssi_dbm
      - k
      - weighting
      - missing
      - window_ms
      - method
      - fill_from_survey
      - created_at
      properties:
        change_db:
          type:
          - number
          - 'null'
          format: double
          description: The tracker's RSSI change threshold, dB; null = the tracker's default.
        created_at:
          type: string
          format: date-time
        default_rssi_dbm:
          type: number
          format: double
        delta_m:
          type:
          - number
          - 'null'
          format: double
        fill_from_survey:
          type: boolean
          description: |-
            Whether `default_rssi_dbm` follows the survey (set from it after each import) or was
            set by a client.
        id:
          type: integer
          format: int64
        k:
          type: integer
          format: int64
        length_m:
          type: number
          format: double
        method:
          $ref: '#/components/schemas/LocateMethod'
          description: 'How live RSSI is matched: `wknn` or `field`.'
        missing:
          $ref: '#/components/schemas/MissingMode'
          description: How readers heard on one side only are compared.
        name:
          type: string
        weighting:
          $ref: '#/components/schemas/Weighting'
          description: How the k nearest reference points are averaged.
        width_m:
          type: number
          format: double
        window_ms:
          type: integer
          format: int64
    SiteDocument:
      type: object
      description: 'One site and everything in it. Training images are not included: the trained detectors are.'
      required:
      - format
      - version
      - site
      properties:
        cameras:
          type: array
          items:
            $ref: '#/components/schemas/CameraDocument'
        detectors:
          type: array
          items:
            $ref: '#/components/schemas/DetectorDocument'
        devices:
          type: array
          items:
            $ref: '#/components/schemas/DeviceDocument'
        fingerprints:
          type: array
          items:
            $ref: '#/components/schemas/FingerprintDocument'
        floorplan:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/FloorPlanDocument'
            description: The site's floor plan (walls, zones, landmarks), when it has one.
        format:
          type: string
          description: Always `tagsight-site`.
          pattern: ^tagsight-site$
        objects:
          type: array
          items:
            $ref: '#/components/schemas/ObjectDocument'
        readers:
          type: array
          items:
            $ref: '#/components/schemas/ReaderDocument'
        site:
          $ref: '#/components/schemas/SiteSettings'
        version:
          type: integer
          format: int32
          maximum: 1
          minimum: 1
      additionalProperties: false
    SiteSettings:
      type: object
      description: A site's settings as exported.
      required:
      - name
      - width_m
      - length_m
      - default_rssi_dbm
      - k
      - weighting
      - missing
      - window_ms
      properties:
        change_db:
          type:
          - number
          - 'null'
          format: double
          maximum: 30
          minimum: 0.5
        default_rssi_dbm:
          type: number
          format: double
          maximum: 0
          minimum: -120
        delta_m:
          type:
          - number
          - 'null'
          format: double
          maximum: 10000
          minimum: 0.01
        k:
          type: integer
          format: int64
          maximum: 100
          minimum: 1
        length_m:
          type: number
          format: double
          maximum: 10000
          minimum: 0.1
        method:
          $ref: '#/components/schemas/LocateMethod'
          description: |-
            Absent in documents exported before sites had a method: `wknn`. Not nullable: absent
            is the way to say "the default".
        missing:
          $ref: '#/components/schemas/MissingMode'
        name:
          $ref: '#/components/schemas/Name'
        weighting:
          $ref: '#/components/schemas/Weighting'
        width_m:
          type: number
          format: double
          maximum: 10000
          minimum: 0.1
        window_ms:
          type: integer
          format: int64
          maximum: 600000
          minimum: 1
      additionalProperties: false
    SiteView:
      allOf:
      - $ref: '#/components/schemas/Site'
      - type: object
        required:
        - effective_delta_m
        - reader_offsets
        properties:
          derived_delta_m:
            type:
            - number
            - 'null'
            format: double
            description: |-
              Leave-one-out p90 error of the survey, clamped to between the survey's grid cell and half
              the floor's diagonal; null until the survey has two positions.
          effective_delta_m:
            type: number
            format: double
            description: '`delta_m` if fixed, else the derived value, else the paper''s 1.04 m.'
          reader_offsets:
            type: array
            items:
              $ref: '#/components/schemas/ReaderOffsetView'
            description: |-
              Each reader's drift since the survey, measured by the site's reference tags (empty
              until one is heard); applied offsets correct live readings before matching.
      description: A site with the RoS half-width in force.
    TimingsMs:
      type: object
      required:
      - decode
      - rfid
      - depth
      - hog
      - total
      properties:
        decode:
          type: number
          format: double
        depth:
          type: number
          format: double
        hog:
          type: number
          format: double
        rfid:
          type: number
          format: double
        total:
          type: number
          format: double
    TrainRequest:
      type: object
      properties:
        c:
          type:
          - number
          - 'null'
          format: double
          description: SVM cost; absent = chosen by 5-fold cross-validation.
          maximum: 1000000
          minimum: 1e-6
        pyramid:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/Pyramid'
            description: |-
              How frames are searched: `exact` (the default, OpenCV's pyramid bit for bit) or `fast`
              (exact once per octave, the levels between approximated).
      additionalProperties: false
    Triple:
      type: array
      items:
        type: number
      maxItems: 3
      minItems: 3
    TuneReport:
      type: object
      description: What `POST /sites/{site}/tune` answers.
      required:
      - applied
      - before
      - after
      - validation
      - candidates
      properties:
        after:
          $ref: '#/components/schemas/ScoreView'
        applied:
          $ref: '#/components/schemas/AppliedSettings'
        before:
          $ref: '#/components/schemas/ScoreView'
          description: The site's settings before, scored the same way.
        candidates:
          type: integer
          description: How many settings were scored.
          minimum: 0
        validation:
          type: string
          description: |-
            `cross_survey` (two or more surveys: train on one, test on the others) or
            `leave_one_out`.
    UpdateSite:
      type: object
      properties:
        change_db:
          type:
          - number
          - 'null'
          format: double
          description: A number fixes the tracker's change threshold; `null` returns to the default.
          maximum: 30
          minimum: 0.5
        default_rssi_dbm:
          type:
          - number
          - 'null'
          format: double
          maximum: 0
          minimum: -120
        delta_m:
          type:
          - number
          - 'null'
          format: double
          description: A number fixes delta; `null` returns to the derived value.
          maximum: 10000
          minimum: 0.01
        k:
          type:
          - integer
          - 'null'
          format: int64
          maximum: 100
          minimum: 1
        length_m:
          type:
          - number
          - 'null'
          format: double
          maximum: 10000
          minimum: 0.1
        method:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/LocateMethod'
        missing:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/MissingMode'
        name:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/Name'
        weighting:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/Weighting'
        width_m:
          type:
          - number
          - 'null'
          format: double
          maximum: 10000
          minimum: 0.1
        window_ms:
          type:
          - integer
          - 'null'
          format: int64
          maximum: 600000
          minimum: 1
      additionalProperties: false
    ViewSummary:
      type: object
      description: How one view's SVM (frontal or side) was trained.
      required:
      - positives
      - negatives
      - hard_negatives
      - c
      - train_accuracy
      properties:
        c:
          type: number
          format: double
        cv_accuracy:
          type:
          - number
          - 'null'
          format: double
        hard_negatives:
          type: integer
          minimum: 0
        negatives:
          type: integer
          minimum: 0
        positives:
          type: integer
          minimum: 0
        train_accuracy:
          type: number
          format: double
    Views:
      type: object
      description: The training summaries of a detector's two views.
      required:
      - frontal
      - side
      properties:
        frontal:
          $ref: '#/components/schemas/ViewSummary'
        side:
          $ref: '#/components/schemas/ViewSummary'
    Weighting:
      type: string
      enum:
      - idw
      - uniform
      - paper
    WindowDocument:
      type: object
      required:
      - width
      - height
      properties:
        height:
          type: integer
          format: int32
          multipleOf: 8
          maximum: 512
          minimum: 16
        width:
          type: integer
          format: int32
          multipleOf: 8
          maximum: 512
          minimum: 16
      additionalProperties: false
    WindowInput:
      type: object
      required:
      - width
      - height
      properties:
        height:
          type: integer
          format: int32
          multipleOf: 8
          maximum: 512
          minimum: 16
        width:
          type: integer
          format: int32
          multipleOf: 8
          maximum: 512
          minimum: 16
      additionalProperties: false
    WorldToCamera:
      type: object
      description: X_cam = R X_world + t (OpenCV's solvePnP convention); `rotation` is row-major.
      required:
      - rotation
      - translation
      properties:
        rotation:
          type: array
          items:
            $ref: '#/components/schemas/Triple'
          description: Three rows of an orthonormal matrix with determinant +1.
          maxItems: 3
          minItems: 3
        translation:
          $ref: '#/components/schemas/Triple'
      additionalProperties: false
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
tags:
- name: sites
  description: Floors and their localisation settings
- name: readers
  description: 'Antennas: the dimensions of a fingerprint'
- name: fingerprints
  description: The surveyed RSSI map
- name: locate
  description: One-off WKNN fixes
- name: captures
  description: Surveying a point from live readings
- name: readings
  description: Live RSSI readings
- name: objects
  description: Tagged objects and where they are
- name: cameras
  description: Calibrated RGB-D cameras
- name: frames
  description: RGB-D frames through the fused pipeline
- name: detectors
  description: HOG-SVM detector training
- name: teaching
  description: 'Training samples from live frames: drawn boxes and RFID-assisted proposals'
- name: devices
  description: 'Real readers: LLRP and Impinj IoT'
- name: stream
  description: Live events
- name: health
  description: Liveness and metrics
