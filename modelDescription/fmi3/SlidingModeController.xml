<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="SlidingModeController" instantiationToken="{61536c25-9d3c-88e5-9d49-89ea2ddc6872}" description="Adaptive super-twisting sliding-mode control (ASTSMC, ASTSMCSC) of a 2-link arm, with the paper's comparison controllers" generationTool="astsmc-fmu 0.1.0" version="0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="SlidingModeController" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="true" providesEvaluateDiscreteStates="false"/>
  <UnitDefinitions>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/></Unit>
    <Unit name="rad/s2"><BaseUnit rad="1" s="-2"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="1/s2"><BaseUnit s="-2"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <Float64Type name="rad" unit="rad"/>
    <Float64Type name="rad/s" unit="rad/s"/>
    <Float64Type name="rad/s2" unit="rad/s2"/>
    <Float64Type name="N.m" unit="N.m"/>
    <Float64Type name="1/s" unit="1/s"/>
    <Float64Type name="kg" unit="kg"/>
    <Float64Type name="m" unit="m"/>
    <Float64Type name="kg.m2" unit="kg.m2"/>
    <Float64Type name="m/s2" unit="m/s2"/>
    <Float64Type name="1/s2" unit="1/s2"/>
    <Float64Type name="s" unit="s"/>
    <EnumerationType name="Controller" description="Control law">
      <Item name="ASTSMC" value="1" description="adaptive super-twisting sliding-mode control, eq. (7)"/>
      <Item name="ASTSMCSC" value="2" description="ASTSMC with saturation compensation, eqs. (25)-(30)"/>
      <Item name="ANFTSMC" value="3" description="adaptive non-singular fast terminal SMC, eq. (38) (ref. [26])"/>
      <Item name="ANSMC" value="4" description="adaptive nonlinear SMC, eq. (39) (ref. [36])"/>
      <Item name="CTC_PD" value="5" description="computed-torque PD baseline tau = C0 dq + G0 + M0 (ddq_ref - Kd de - Kp e)"/>
    </EnumerationType>
    <EnumerationType name="AdaptiveLaw" description="Adaptive law of L for ASTSMC and ASTSMCSC">
      <Item name="paper_eq8" value="1" description="eq. (8)/(30): dL = r sign(|s| - sigma) while L &gt;= L_min, kappa below"/>
      <Item name="ref29_eq40" value="2" description="eq. (40), ref. [29]: dL = r while |s| &gt; 0, else 0"/>
    </EnumerationType>
    <EnumerationType name="ChiForm" description="Auxiliary system (26) of ASTSMCSC">
      <Item name="printed" value="1" description="as printed: dchi = -a chi + (tau - tau_cmd)"/>
      <Item name="m0_scaled" value="2" description="dchi = -a chi + M0^-1 (tau - tau_cmd), exact cancellation in ds_bar"/>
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
    <Float64 name="time" valueReference="87" description="Simulation time" causality="independent" variability="continuous" declaredType="s"/>
    <Clock name="sample_clock" valueReference="88" description="Sample instants startTime + k sample_period of the model (interval: the start value of sample_period, s); activate it at each one under eventModeUsed" causality="input" intervalVariability="constant" intervalDecimal="0.001"/>
    <Float64 name="q" valueReference="0" description="Measured angle of joint i" causality="input" variability="continuous" declaredType="rad" start="0.0 0.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="dq" valueReference="2" description="Measured velocity of joint i" causality="input" variability="continuous" declaredType="rad/s" start="0.0 0.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="q_ref" valueReference="4" description="Reference angle of joint i" causality="input" variability="continuous" declaredType="rad" start="0.0 0.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="dq_ref" valueReference="6" description="Reference velocity of joint i" causality="input" variability="continuous" declaredType="rad/s" start="0.0 0.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="ddq_ref" valueReference="8" description="Reference acceleration of joint i" causality="input" variability="continuous" declaredType="rad/s2" start="0.0 0.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="tau" valueReference="10" description="Saturated torque of joint i (what the plant gets), eq. (25)" causality="output" variability="discrete" initial="calculated" clocks="88" declaredType="N.m">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="tau_cmd" valueReference="12" description="Commanded torque of joint i before saturation" causality="output" variability="discrete" initial="calculated" clocks="88" declaredType="N.m">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="e" valueReference="14" description="Tracking error q - q_ref of joint i" causality="output" variability="discrete" initial="calculated" clocks="88" declaredType="rad">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="s" valueReference="16" description="Sliding variable of joint i (s_bar = s - chi for ASTSMCSC; the law's own surface for ANFTSMC/ANSMC)" causality="output" variability="discrete" initial="calculated" clocks="88" declaredType="rad/s">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="L" valueReference="18" description="Adaptive coefficient L at this communication point (ASTSMC/ASTSMCSC; L0 otherwise)" causality="output" variability="discrete" initial="calculated" clocks="88"/>
    <Float64 name="delta" valueReference="19" description="delta of eq. (7) (ASTSMC/ASTSMCSC) or delta_hat of eq. (39) (ANSMC), joint i" causality="output" variability="discrete" initial="calculated" clocks="88" declaredType="rad/s2">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="chi" valueReference="21" description="Auxiliary state chi of eq. (26), joint i (ASTSMCSC; 0 otherwise)" causality="output" variability="discrete" initial="calculated" clocks="88" declaredType="rad/s">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="b_hat" valueReference="23" description="Adaptive gains b0_hat, b1_hat, b2_hat of eq. (38) (ANFTSMC; 0 otherwise)" causality="output" variability="discrete" initial="calculated" clocks="88">
      <Dimension start="3"/>
    </Float64>
    <Boolean name="gain_condition_ok" valueReference="26" description="Whether the gain condition (11) 9 k1^2 k2^2 + 8 k2^2 k3 &lt; 4 k3 k4 holds on both joints" causality="output" variability="discrete" initial="calculated"/>
    <Enumeration name="controller" valueReference="27" description="Control law" causality="parameter" variability="fixed" initial="exact" declaredType="Controller" start="1"/>
    <Enumeration name="adaptive_law" valueReference="28" description="Adaptive law of L (ASTSMC, ASTSMCSC)" causality="parameter" variability="fixed" initial="exact" declaredType="AdaptiveLaw" start="1"/>
    <Enumeration name="chi_form" valueReference="29" description="Form of the auxiliary system (26) (ASTSMCSC)" causality="parameter" variability="fixed" initial="exact" declaredType="ChiForm" start="1"/>
    <Float64 name="alpha" valueReference="30" description="Exponent alpha of the surface (2), 0 &lt; alpha &lt; 1" causality="parameter" variability="fixed" initial="exact" start="0.5"/>
    <Float64 name="theta" valueReference="31" description="Switching threshold theta of mu (3) on |e|^(1-alpha), joint i (&gt; 0)" causality="parameter" variability="fixed" initial="exact" start="0.1 0.1">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="hbar1" valueReference="33" description="Linear gain hbar1 of the surface (2), joint i" causality="parameter" variability="tunable" initial="exact" declaredType="1/s" start="1.0 1.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="hbar2" valueReference="35" description="Gain hbar2 of the terminal term of the surface (2), joint i" causality="parameter" variability="tunable" initial="exact" start="1.0 1.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="k1" valueReference="37" description="Gain k1 of eq. (7), joint i" causality="parameter" variability="tunable" initial="exact" start="1.0 1.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="k2" valueReference="39" description="Gain k2 of eq. (7), joint i" causality="parameter" variability="tunable" initial="exact" start="1.0 1.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="k3" valueReference="41" description="Gain k3 of eq. (7), joint i" causality="parameter" variability="tunable" initial="exact" start="1.0 1.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="k4" valueReference="43" description="Gain k4 of eq. (7), joint i" causality="parameter" variability="tunable" initial="exact" start="1.0 1.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="L0" valueReference="45" description="Initial adaptive coefficient L (&gt; 0)" causality="parameter" variability="fixed" initial="exact" start="1.0"/>
    <Float64 name="L_min" valueReference="46" description="Floor L_min of law (8) (&gt; 0)" causality="parameter" variability="fixed" initial="exact" start="0.1"/>
    <Float64 name="r" valueReference="47" description="Rate r of laws (8) and (40) (&gt; 0); with (8), sample_period must be shorter than L_min/r" causality="parameter" variability="fixed" initial="exact" declaredType="1/s" start="10.0"/>
    <Float64 name="kappa" valueReference="48" description="Recovery rate kappa of law (8) below L_min (&gt; 0)" causality="parameter" variability="tunable" initial="exact" declaredType="1/s" start="2.0"/>
    <Float64 name="sigma" valueReference="49" description="Dead zone sigma of law (8) on ||s|| (&gt;= 0; not given by the paper)" causality="parameter" variability="tunable" initial="exact" declaredType="rad/s" start="0.05"/>
    <Float64 name="a" valueReference="50" description="Decay rate a of the auxiliary system (26), joint i" causality="parameter" variability="tunable" initial="exact" declaredType="1/s" start="5.0 5.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="tau_max" valueReference="52" description="Upper torque limit tau_u of joint i, eq. (25)" causality="parameter" variability="fixed" initial="exact" declaredType="N.m" start="1000000.0 1000000.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="tau_min" valueReference="54" description="Lower torque limit tau_l of joint i, eq. (25) (&lt;= tau_max[i])" causality="parameter" variability="fixed" initial="exact" declaredType="N.m" start="-1000000.0 -1000000.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="m1_nom" valueReference="56" description="Nominal point mass of link 1 (m10, &gt; 0)" causality="parameter" variability="fixed" initial="exact" declaredType="kg" start="0.3"/>
    <Float64 name="m2_nom" valueReference="57" description="Nominal point mass of link 2 (m20, &gt; 0)" causality="parameter" variability="fixed" initial="exact" declaredType="kg" start="1.0"/>
    <Float64 name="l1_nom" valueReference="58" description="Nominal length of link 1 (l10, &gt; 0)" causality="parameter" variability="fixed" initial="exact" declaredType="m" start="1.0"/>
    <Float64 name="l2_nom" valueReference="59" description="Nominal length of link 2 (l20, &gt; 0)" causality="parameter" variability="fixed" initial="exact" declaredType="m" start="0.8"/>
    <Float64 name="J1_nom" valueReference="60" description="Nominal inertia at joint 1 (J10, &gt; 0)" causality="parameter" variability="fixed" initial="exact" declaredType="kg.m2" start="3.0"/>
    <Float64 name="J2_nom" valueReference="61" description="Nominal inertia at joint 2 (J20, &gt; 0)" causality="parameter" variability="fixed" initial="exact" declaredType="kg.m2" start="3.0"/>
    <Float64 name="g_nom" valueReference="62" description="Nominal gravitational acceleration" causality="parameter" variability="fixed" initial="exact" declaredType="m/s2" start="9.8"/>
    <Float64 name="anftsmc_l1" valueReference="63" description="ANFTSMC surface gain l1, joint i" causality="parameter" variability="tunable" initial="exact" start="0.1 0.1">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="anftsmc_l2" valueReference="65" description="ANFTSMC surface gain l2, joint i (&gt; 0)" causality="parameter" variability="tunable" initial="exact" start="0.1 0.1">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="anftsmc_beta1" valueReference="67" description="ANFTSMC exponent beta1 (&gt;= 1)" causality="parameter" variability="fixed" initial="exact" start="2.0"/>
    <Float64 name="anftsmc_beta2" valueReference="68" description="ANFTSMC exponent beta2 (1 &lt; beta2 &lt; 2)" causality="parameter" variability="fixed" initial="exact" start="1.5"/>
    <Float64 name="anftsmc_h" valueReference="69" description="ANFTSMC linear reaching gain h, joint i" causality="parameter" variability="tunable" initial="exact" declaredType="1/s" start="5.0 5.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="anftsmc_lambda0" valueReference="71" description="ANFTSMC adaptation rate of b0_hat" causality="parameter" variability="tunable" initial="exact" start="50.0"/>
    <Float64 name="anftsmc_lambda1" valueReference="72" description="ANFTSMC adaptation rate of b1_hat" causality="parameter" variability="tunable" initial="exact" start="50.0"/>
    <Float64 name="anftsmc_lambda2" valueReference="73" description="ANFTSMC adaptation rate of b2_hat" causality="parameter" variability="tunable" initial="exact" start="20.0"/>
    <Float64 name="ansmc_rho" valueReference="74" description="ANSMC surface gain rho, joint i" causality="parameter" variability="tunable" initial="exact" declaredType="1/s" start="5.0 5.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="ansmc_G" valueReference="76" description="ANSMC surface matrix G (diagonal), joint i" causality="parameter" variability="tunable" initial="exact" start="1.0 1.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="ansmc_varsigma1" valueReference="78" description="ANSMC reaching gain varsigma1, joint i" causality="parameter" variability="tunable" initial="exact" declaredType="1/s" start="20.0 20.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="ansmc_varsigma2" valueReference="80" description="ANSMC adaptation rate varsigma2 of delta_hat, joint i" causality="parameter" variability="tunable" initial="exact" start="10.0 10.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="ctc_kp" valueReference="82" description="CTC_PD proportional gain Kp, joint i (not in the paper)" causality="parameter" variability="tunable" initial="exact" declaredType="1/s2" start="100.0 100.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="ctc_kd" valueReference="84" description="CTC_PD derivative gain Kd, joint i (not in the paper)" causality="parameter" variability="tunable" initial="exact" declaredType="1/s" start="20.0 20.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="sample_period" valueReference="86" description="Sample period Ts of the controller (&gt; 0; &lt; L_min/r for ASTSMC/ASTSMCSC with paper_eq8); a communication step takes every sample instant it spans" causality="parameter" variability="fixed" initial="exact" declaredType="s" start="0.001"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="10" dependencies="88 0 2 4 6 8" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
    <Output valueReference="12" dependencies="88 0 2 4 6 8" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
    <Output valueReference="14" dependencies="88 0 2 4 6 8" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
    <Output valueReference="16" dependencies="88 0 2 4 6 8" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
    <Output valueReference="18" dependencies="88" dependenciesKind="dependent"/>
    <Output valueReference="19" dependencies="88" dependenciesKind="dependent"/>
    <Output valueReference="21" dependencies="88" dependenciesKind="dependent"/>
    <Output valueReference="23" dependencies="88" dependenciesKind="dependent"/>
    <Output valueReference="26" dependencies="" dependenciesKind=""/>
    <InitialUnknown valueReference="26" dependencies="27 28 29 30 31 33 35 37 39 41 43 45 46 47 48 49 50 52 54 56 57 58 59 60 61 62 63 65 67 68 69 71 72 73 74 76 78 80 82 84 86" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
  </ModelStructure>
</fmiModelDescription>
