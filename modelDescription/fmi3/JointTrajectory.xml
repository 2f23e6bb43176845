<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="JointTrajectory" instantiationToken="{b5e240be-ea4b-a09d-5b14-c2681e8222da}" description="Reference position, velocity and acceleration for a 2-joint arm (paper Sections 5.2 and 5.4)" generationTool="astsmc-fmu 0.1.0" version="0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="JointTrajectory" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>
  <UnitDefinitions>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/></Unit>
    <Unit name="rad/s2"><BaseUnit rad="1" s="-2"/></Unit>
    <Unit name="Hz"><BaseUnit s="-1"/></Unit>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <Float64Type name="rad" unit="rad"/>
    <Float64Type name="rad/s" unit="rad/s"/>
    <Float64Type name="rad/s2" unit="rad/s2"/>
    <Float64Type name="Hz" unit="Hz"/>
    <Float64Type name="1/s" unit="1/s"/>
    <Float64Type name="s" unit="s"/>
    <EnumerationType name="Profile" description="Family of reference signals">
      <Item name="sinusoid" value="1" description="offset + amplitude sin(2 pi frequency t + phase) (paper, Section 5.2)"/>
      <Item name="exponential" value="2" description="exp_c0 + exp_c1 exp(-exp_rate1 t) + exp_c2 exp(-exp_rate2 t) (paper, Section 5.4)"/>
      <Item name="constant" value="3" description="q_const, zero velocity and acceleration"/>
      <Item name="quintic" value="4" description="rest-to-rest minimum-jerk move from q_start to q_end over [t_start, t_start + duration]"/>
    </EnumerationType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Model messages: initialization diagnostics such as the gain condition"/>
    <Category name="logStatusWarning" description="Warnings: findings logged with status fmi3Warning by a call that did its job and returns fmi3OK (always passed to the logger)"/>
    <Category name="logStatusError" description="Messages of calls that return fmi3Error (always passed to the logger)"/>
    <Category name="logStatusFatal" description="Messages of calls that return fmi3Fatal (always passed to the logger)"/>
    <Category name="logCalls" description="Every FMI function call with its arguments"/>
    <Category name="logAll" description="All of the above"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="20.0" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="31" description="Simulation time" causality="independent" variability="continuous" declaredType="s"/>
    <Float64 name="q_ref" valueReference="0" description="Reference position of joint i" causality="output" variability="continuous" initial="calculated" declaredType="rad">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="dq_ref" valueReference="2" description="Reference velocity of joint i" causality="output" variability="continuous" initial="calculated" declaredType="rad/s">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="ddq_ref" valueReference="4" description="Reference acceleration of joint i" causality="output" variability="continuous" initial="calculated" declaredType="rad/s2">
      <Dimension start="2"/>
    </Float64>
    <Enumeration name="profile" valueReference="6" description="Which reference profile" causality="parameter" variability="fixed" initial="exact" declaredType="Profile" start="1"/>
    <Float64 name="amplitude" valueReference="7" description="Sinusoid amplitude, joint i" causality="parameter" variability="fixed" initial="exact" declaredType="rad" start="0.5 0.4">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="frequency" valueReference="9" description="Sinusoid frequency, joint i" causality="parameter" variability="fixed" initial="exact" declaredType="Hz" start="0.1 0.1">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="phase" valueReference="11" description="Sinusoid phase, joint i" causality="parameter" variability="fixed" initial="exact" declaredType="rad" start="1.5707963267948966 0.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="offset" valueReference="13" description="Sinusoid offset, joint i" causality="parameter" variability="fixed" initial="exact" declaredType="rad" start="0.0 0.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="exp_c0" valueReference="15" description="Exponential profile: constant term, joint i" causality="parameter" variability="fixed" initial="exact" declaredType="rad" start="1.25 1.25">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="exp_c1" valueReference="17" description="Exponential profile: coefficient of exp(-exp_rate1 t), joint i" causality="parameter" variability="fixed" initial="exact" declaredType="rad" start="-1.4 1.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="exp_c2" valueReference="19" description="Exponential profile: coefficient of exp(-exp_rate2 t), joint i" causality="parameter" variability="fixed" initial="exact" declaredType="rad" start="0.35 -0.25">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="exp_rate1" valueReference="21" description="Exponential profile: first decay rate" causality="parameter" variability="fixed" initial="exact" declaredType="1/s" start="1.0"/>
    <Float64 name="exp_rate2" valueReference="22" description="Exponential profile: second decay rate" causality="parameter" variability="fixed" initial="exact" declaredType="1/s" start="4.0"/>
    <Float64 name="q_const" valueReference="23" description="Constant profile: set point of joint i" causality="parameter" variability="tunable" initial="exact" declaredType="rad" start="0.0 0.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="q_start" valueReference="25" description="Quintic profile: start position of joint i" causality="parameter" variability="fixed" initial="exact" declaredType="rad" start="0.0 0.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="q_end" valueReference="27" description="Quintic profile: end position of joint i" causality="parameter" variability="fixed" initial="exact" declaredType="rad" start="1.0 1.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="t_start" valueReference="29" description="Quintic profile: start time of the move" causality="parameter" variability="fixed" initial="exact" declaredType="s" start="0.0"/>
    <Float64 name="duration" valueReference="30" description="Quintic profile: duration of the move" causality="parameter" variability="fixed" initial="exact" declaredType="s" min="0.0" start="5.0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="0" dependencies="" dependenciesKind=""/>
    <Output valueReference="2" dependencies="" dependenciesKind=""/>
    <Output valueReference="4" dependencies="" dependenciesKind=""/>
    <InitialUnknown valueReference="0" dependencies="6 7 9 11 13 15 17 19 21 22 23 25 27 29 30" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="2" dependencies="6 7 9 11 13 15 17 19 21 22 23 25 27 29 30" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="4" dependencies="6 7 9 11 13 15 17 19 21 22 23 25 27 29 30" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
  </ModelStructure>
</fmiModelDescription>
